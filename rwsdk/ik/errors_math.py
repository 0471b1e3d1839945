"""Pose residuals between achieved and target TCP poses, in plain numpy (independent of the solvers)."""

from __future__ import annotations

import numpy as np


def pose_errors(achieved: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position error (T,) [m] and geodesic orientation error (T,) [rad] of poses (T, 4, 4).

    The angle is atan2(|vee(E - E^T)| / 2, (tr E - 1) / 2) with E = R_achieved^T R_target, accurate
    near 0 and near pi (unlike arccos of the trace alone).
    """
    achieved = np.asarray(achieved, dtype=float)
    targets = np.asarray(targets, dtype=float)
    pos = np.linalg.norm(achieved[..., :3, 3] - targets[..., :3, 3], axis=-1)
    E = np.swapaxes(achieved[..., :3, :3], -1, -2) @ targets[..., :3, :3]
    s = 0.5 * np.linalg.norm(
        np.stack([E[..., 2, 1] - E[..., 1, 2], E[..., 0, 2] - E[..., 2, 0], E[..., 1, 0] - E[..., 0, 1]], -1), axis=-1
    )
    c = 0.5 * (np.trace(E, axis1=-2, axis2=-1) - 1.0)
    return pos, np.arctan2(s, c)
