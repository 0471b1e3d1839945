"""Feature statistics of a LeRobot v3 dataset (``meta/stats.json`` and the per-episode ``stats/*`` columns)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

STAT_NAMES = ("min", "max", "mean", "std", "count")


def array_stats(x: NDArray[Any]) -> dict[str, Any]:
    """Per-dimension stats of a (N, D) numeric feature: min, max, mean, std (D,) and count (1,)."""
    x = np.asarray(x, dtype=np.float64).reshape(len(x), -1)
    return {
        "min": x.min(axis=0).tolist(),
        "max": x.max(axis=0).tolist(),
        "mean": x.mean(axis=0).tolist(),
        "std": x.std(axis=0).tolist(),
        "count": [len(x)],
    }


def image_stats(frames: NDArray[np.uint8], max_frames: int = 64) -> dict[str, Any]:
    """Per-channel stats of (T, H, W, 3) uint8 frames scaled to [0, 1], shaped (3, 1, 1) like LeRobot's.

    At most ``max_frames`` evenly spaced frames are used; ``count`` is the number of frames used.
    """
    idx = np.unique(np.linspace(0, len(frames) - 1, min(len(frames), max_frames)).astype(int))
    px = frames[idx].astype(np.float64).reshape(-1, 3) / 255.0

    def c(v: NDArray[np.float64]) -> list[list[list[float]]]:
        return [[[float(a)]] for a in v]

    return {"min": c(px.min(0)), "max": c(px.max(0)), "mean": c(px.mean(0)), "std": c(px.std(0)), "count": [len(idx)]}


def merge_stats(parts: list[dict[str, Any]]) -> dict[str, Any]:
    """Dataset stats from per-episode stats (count-weighted mean and pooled variance, exact)."""
    counts = np.array([p["count"][0] for p in parts], dtype=np.float64)
    means = np.array([p["mean"] for p in parts], dtype=np.float64)
    stds = np.array([p["std"] for p in parts], dtype=np.float64)
    w = (counts / counts.sum()).reshape((-1,) + (1,) * (means.ndim - 1))
    mean = (w * means).sum(axis=0)
    var = (w * (stds**2 + (means - mean) ** 2)).sum(axis=0)
    return {
        "min": np.min([p["min"] for p in parts], axis=0).tolist(),
        "max": np.max([p["max"] for p in parts], axis=0).tolist(),
        "mean": mean.tolist(),
        "std": np.sqrt(var).tolist(),
        "count": [int(counts.sum())],
    }
