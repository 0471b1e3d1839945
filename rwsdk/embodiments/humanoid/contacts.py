"""Foot contact from the human motion: the foot is low and (nearly) still.

A foot is in contact on a frame when its lower joint (ankle or toe) is within ``height`` of that
joint's resting height (its 10th height percentile over the sequence) and the mean horizontal speed of
ankle and toe is below ``speed``. Contact runs shorter than ``min_frames`` are dropped and gaps shorter
than ``min_frames`` between two runs are filled. A run during which the human foot drifts more than
``drift`` from where the run started (a pivot, a shuffle) is split: the frames where the drift is
exceeded end the run and ``gap`` frames of swing follow before a new run starts, so each run can be
held at one pose (the robot re-places its foot instead of sliding it).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def _runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """[start, stop) of the True runs of ``mask``."""
    from rwsdk.core.runs import true_runs

    return true_runs(mask)


def contact_runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """The contact phases [start, stop) of a (T,) contact mask."""
    return _runs(np.asarray(mask, bool))


def detect_contacts(
    ankle: NDArray[np.float64],
    toe: NDArray[np.float64],
    timestamps: NDArray[np.float64],
    *,
    height: float = 0.04,
    speed: float = 0.3,
    min_frames: int = 4,
    drift: float = 0.04,
    gap: int = 3,
) -> NDArray[np.bool_]:
    """(T,) contact mask of one foot from its ankle and toe positions (T, 3) [m], z up; speeds in m/s."""
    n = len(timestamps)
    if n < 2:
        return np.ones(n, bool)
    low = np.minimum(ankle[:, 2] - np.percentile(ankle[:, 2], 10), toe[:, 2] - np.percentile(toe[:, 2], 10)) < height
    mid = 0.5 * (ankle + toe)[:, :2]
    v = np.linalg.norm(np.gradient(mid, timestamps, axis=0), axis=1)
    mask = low & (v < speed)
    for a, b in _runs(~mask):
        if 0 < a and b < n and b - a < min_frames:
            mask[a:b] = True
    mid_all = 0.5 * (ankle + toe)
    for a, b in _runs(mask):
        start = a
        t = a
        while t < b:
            if np.linalg.norm(mid_all[t, :2] - mid_all[start, :2]) > drift:
                mask[t : min(t + gap, b)] = False
                start = t = min(t + gap, b)
                continue
            t += 1
    for a, b in _runs(mask):
        if b - a < min_frames:
            mask[a:b] = False
    return mask
