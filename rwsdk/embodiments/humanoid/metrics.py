"""Humanoid metrics of a solved sequence, recomputed from the configurations by forward kinematics.

- keypoint error [m]: distance of each active robot point to its scaled human target (mean, max);
- foot sliding [m per contact frame]: horizontal displacement of the sole centre between consecutive
  frames in which that foot is in contact (mean and max);
- ground penetration [m]: the deepest sole corner below z = 0 over all frames;
- jitter [rad/s^2]: mean |second finite difference| of the actuated joints over dt^2.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.humanoid.model import HumanoidModel


def forward_points(hm: HumanoidModel, qs: NDArray[np.float64]) -> tuple[NDArray, NDArray, NDArray]:
    """Body points (T, K, 3), sole corners (T, 2, C, 3) and sole centres (T, 2, 3) [m] of configurations (T, nq)."""
    import pinocchio as pin

    K, C = len(hm.point_ids), hm.corner_ids.shape[1]
    pts, corners = np.empty((len(qs), K, 3)), np.empty((len(qs), 2, C, 3))
    for t, q in enumerate(qs):
        pin.framesForwardKinematics(hm.model, hm.data, q)
        pts[t] = [hm.data.oMf[i].translation for i in hm.point_ids]
        corners[t] = [[hm.data.oMf[int(i)].translation for i in side] for side in hm.corner_ids]
    return pts, corners, corners.mean(axis=2)


def humanoid_metrics(
    hm: HumanoidModel,
    qs: NDArray[np.float64],
    targets: NDArray[np.float64],
    active: NDArray[np.bool_],
    contact: NDArray[np.bool_],
    timestamps: NDArray[np.float64],
    floor: float = 0.0,
) -> tuple[dict[str, Any], NDArray[np.float64]]:
    """The metrics dict and the per-frame mean keypoint error (T,) [m].

    Args:
        qs: (T, nq); targets: (T, K, 3) [m]; active: (K,) points with a position task;
        contact: (2, T) left/right contact masks; timestamps: (T,) [s]; floor: [m] floor height.
    """
    pts, corners, soles = forward_points(hm, qs)
    err = np.linalg.norm(pts[:, active] - targets[:, active], axis=-1)
    slide = []
    for side in (0, 1):
        both = contact[side][1:] & contact[side][:-1]
        d = np.linalg.norm(np.diff(soles[:, side, :2], axis=0), axis=-1)
        slide.extend(d[both].tolist())
    slide_arr = np.array(slide)
    dt = float(np.mean(np.diff(timestamps))) if len(timestamps) > 1 else 1.0
    jitter = float(np.abs(np.diff(qs[:, 7:], n=2, axis=0)).mean() / dt**2) if len(qs) > 2 else 0.0
    metrics = {
        "keypoint_error_mean_m": float(err.mean()),
        "keypoint_error_max_m": float(err.max()),
        "foot_sliding_m_per_contact_frame": float(slide_arr.mean()) if len(slide_arr) else 0.0,
        "foot_sliding_max_m": float(slide_arr.max()) if len(slide_arr) else 0.0,
        "contact_frames": [int(contact[0].sum()), int(contact[1].sum())],
        "max_ground_penetration_m": float(max(0.0, floor - corners[..., 2].min())),
        "jitter_rad_s2": jitter,
    }
    return metrics, err.mean(axis=1)
