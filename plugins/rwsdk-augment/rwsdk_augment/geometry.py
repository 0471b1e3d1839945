"""Small SE(3) helpers of the augmenters (NaN-preserving)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

S = np.diag([-1.0, 1.0, 1.0])
"""Reflection about the canonical x = 0 plane."""
R_Y_PI = np.diag([-1.0, 1.0, -1.0])
"""Rotation by pi about y: restores a right-handed hand frame after the reflection."""


def mirror_poses(T: NDArray[np.float64], hand: bool) -> NDArray[np.float64]:
    """(T, 4, 4) -> mirrored poses: p' = S p, R' = S R S (R_y(pi) on the right for a hand frame); det stays +1."""
    out = T.copy()
    R = S @ T[:, :3, :3] @ S
    out[:, :3, :3] = R @ R_Y_PI if hand else R
    out[:, :3, 3] = T[:, :3, 3] @ S.T
    return out


def twist_about_z(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """(T, 3, 3) rotations -> (T,) [rad] twist of R_t R_0^T about world z (swing-twist), NaN where R is NaN."""
    from rwsdk.conventions import matrix_to_quat_wxyz

    out = np.full(len(R), np.nan)
    ok = np.isfinite(R).all(axis=(1, 2))
    if not ok.any():
        return out
    R0 = R[np.flatnonzero(ok)[0]]
    q = matrix_to_quat_wxyz(R[ok] @ R0.T)
    out[ok] = 2.0 * np.arctan2(q[:, 3], q[:, 0])
    return np.where(out > np.pi, out - 2 * np.pi, np.where(out < -np.pi, out + 2 * np.pi, out))
