"""Feature statistics of a LeRobot v3 dataset (``meta/stats.json`` and the per-episode ``stats/*`` columns)."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
from numpy.typing import NDArray

STAT_NAMES = ("min", "max", "mean", "std", "count")


def array_stats(x: NDArray[Any]) -> dict[str, Any]:
    """Per-dimension stats of a (N, D) numeric or bool feature: min, max, mean, std (D,) and count (1,).

    NaN entries (an object or hand not valid on a frame) are left out of their dimension's stats; a dimension
    that is NaN on every frame has NaN stats. ``count`` is N, the frames.
    """
    x = np.asarray(x, dtype=np.float64).reshape(len(x), -1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN dimensions give NaN, which is what they are
        return {
            "min": np.nanmin(x, axis=0).tolist(),
            "max": np.nanmax(x, axis=0).tolist(),
            "mean": np.nanmean(x, axis=0).tolist(),
            "std": np.nanstd(x, axis=0).tolist(),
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
    shape = (-1,) + (1,) * (means.ndim - 1)
    w = np.where(np.isnan(means), 0.0, counts.reshape(shape))  # an episode whose dimension is all NaN adds nothing
    with warnings.catch_warnings(), np.errstate(invalid="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        w = w / w.sum(axis=0)
        mean = np.nansum(w * means, axis=0) / np.where(np.isnan(w).all(axis=0), np.nan, 1.0)
        var = np.nansum(w * (stds**2 + (means - mean) ** 2), axis=0) / np.where(np.isnan(w).all(axis=0), np.nan, 1.0)
        lo, hi = np.nanmin([p["min"] for p in parts], axis=0), np.nanmax([p["max"] for p in parts], axis=0)
    return {
        "min": lo.tolist(),
        "max": hi.tolist(),
        "mean": mean.tolist(),
        "std": np.sqrt(var).tolist(),
        "count": [int(counts.sum())],
    }
