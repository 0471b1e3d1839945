"""Keypoint error against a reference up to a per-frame rotation about the wrist.

Used to validate the estimator on recorded keypoints stored in another wrist frame (e.g.
dex-retargeting's MANO-convention frame): both sets are made wrist-relative, the best rotation
per frame is found with the Kabsch / Umeyama SVD (proper rotation, det +1, no scaling), and the
residual distances are reported. Bone lengths give a rotation-free check of scale.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import WRIST

BONES = tuple(
    (p, c) for f in range(5) for p, c in zip((0, 1 + 4 * f, 2 + 4 * f, 3 + 4 * f), (1 + 4 * f, 2 + 4 * f, 3 + 4 * f, 4 + 4 * f))
)
"""The 20 (parent, child) keypoint pairs of the MediaPipe hand skeleton."""


def kabsch_rotation(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Proper rotation R (3, 3) minimising sum |R a_i - b_i|^2 for points (N, 3)."""
    U, _, Vt = np.linalg.svd(a.T @ b)
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    return Vt.T @ np.diag([1.0, 1.0, d]) @ U.T


def wrist_aligned_errors(est: NDArray[np.float64], ref: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per-keypoint distances (T, 21) [m] after wrist-relative rotation alignment, NaN on frames
    where either input has NaN.

    Args:
        est, ref: (T, 21, 3) [m] keypoints, any frames.
    """
    a = est - est[:, WRIST : WRIST + 1]
    b = ref - ref[:, WRIST : WRIST + 1]
    out = np.full(a.shape[:2], np.nan)
    for t in np.flatnonzero(np.isfinite(a).all(axis=(1, 2)) & np.isfinite(b).all(axis=(1, 2))):
        R = kabsch_rotation(a[t], b[t])
        out[t] = np.linalg.norm(a[t] @ R.T - b[t], axis=1)
    return out


def bone_lengths(kp: NDArray[np.float64]) -> NDArray[np.float64]:
    """(T, 20) [m] lengths of the skeleton's bones."""
    p, c = np.array(BONES).T
    return np.linalg.norm(kp[:, c] - kp[:, p], axis=-1)
