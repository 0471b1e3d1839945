"""Hand-specific quality numbers of a retargeted sequence (stored under ``metadata["hand_metrics"]``)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray


def tip_errors(robot_tips: NDArray[np.float64], target_tips: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per-frame, per-tip distance (T, F) [m] between reached and scaled human fingertips (palm frame)."""
    return np.linalg.norm(robot_tips - target_tips, axis=-1)


def jitter(q: NDArray[np.float64], valid: NDArray[np.bool_]) -> float:
    """Mean |second difference| of the joint angles [rad] over runs of three valid frames (0 when none)."""
    ok = valid[2:] & valid[1:-1] & valid[:-2]
    if len(q) < 3 or not ok.any():
        return 0.0
    d2 = q[2:] - 2 * q[1:-1] + q[:-2]
    return float(np.abs(d2[ok]).mean())


def pinch_error(
    robot_tips: NDArray[np.float64],
    target_tips: NDArray[np.float64],
    human_dist: NDArray[np.float64],
    thumb: int,
    threshold: float,
) -> tuple[float | None, int]:
    """Mean |robot - scaled human| thumb-to-finger tip distance [m] over pinching (frame, finger) pairs.

    ``human_dist`` (T, F): unscaled human thumb-to-tip distances [m]; a pair pinches below ``threshold``.
    Returns (error or None when nothing pinches, number of pinching pairs).
    """
    d_r = np.linalg.norm(robot_tips - robot_tips[:, thumb : thumb + 1], axis=-1)
    d_t = np.linalg.norm(target_tips - target_tips[:, thumb : thumb + 1], axis=-1)
    mask = human_dist < threshold
    mask[:, thumb] = False
    if not mask.any():
        return None, 0
    return float(np.abs(d_r - d_t)[mask].mean()), int(mask.sum())


def summarize(
    errors: NDArray[np.float64],
    valid: NDArray[np.bool_],
    q: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    pinch: tuple[float | None, int],
    scaling: float,
    objective: str,
) -> dict[str, Any]:
    """The ``hand_metrics`` dict: fingertip error mean / max [m], pinch error [m], jitter [rad], limit violations."""
    e = errors[valid]
    viol = int(((q < lower - 1e-9) | (q > upper + 1e-9)).any(axis=1).sum())
    return {
        "objective": objective,
        "scaling": float(scaling),
        "fingertip_err_mean_m": float(e.mean()) if e.size else None,
        "fingertip_err_max_m": float(e.max()) if e.size else None,
        "pinch_dist_err_m": pinch[0],
        "pinch_pairs": pinch[1],
        "jitter_rad": jitter(q, valid),
        "limit_violations": viol,
        "valid_frames": int(valid.sum()),
    }
