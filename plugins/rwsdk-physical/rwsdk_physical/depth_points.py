"""Back-projection of masked depth and robust extents of the resulting point cloud."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

MAD_TO_SIGMA = 1.4826
"""Median absolute deviation of a normal distribution, in standard deviations (1 / 0.6745)."""


def backproject(depth: NDArray[np.float64], mask: NDArray[np.bool_], K: NDArray[np.float64]) -> NDArray[np.float64]:
    """Camera-frame points of the masked pixels with a finite, positive depth.

    Args:
        depth: (H, W) [m] z-depth along the optical axis (0 / NaN: no measurement).
        mask: (H, W) bool, the object's pixels.
        K: (3, 3) intrinsics [px].

    Returns:
        (N, 3) [m] points ``z * K^-1 (u, v, 1)`` with pixel centres at integer (u, v).
    """
    ok = mask & np.isfinite(depth) & (depth > 0)
    v, u = np.nonzero(ok)
    z = depth[v, u]
    x = (u - K[0, 2] - K[0, 1] * (v - K[1, 2]) / K[1, 1]) / K[0, 0]
    y = (v - K[1, 2]) / K[1, 1]
    return np.stack([x * z, y * z, z], axis=1)


def robust_inliers(points: NDArray[np.float64], k: float = 3.0) -> NDArray[np.bool_]:
    """(N,) bool: points within ``k`` robust standard deviations (MAD * 1.4826) of the median on every axis.

    For a surface of extent 2a the per-axis spread is about a/2 MAD, so k = 3 keeps every true point
    (3 * 1.4826 * a/2 > a) while rejecting depth outliers (flying pixels, background) beyond it.
    """
    med = np.median(points, axis=0)
    mad = np.median(np.abs(points - med), axis=0) * MAD_TO_SIGMA
    return np.all(np.abs(points - med) <= k * np.maximum(mad, 1e-12), axis=1)


def robust_bounds(points: NDArray[np.float64], k: float = 3.0, clip: float = 0.5) -> NDArray[np.float64]:
    """(2, 3) [m] lower / upper corners: per-axis ``clip`` and ``100 - clip`` percentiles of the MAD inliers
    (the percentile removes the depth noise's tails and the outliers the MAD test kept)."""
    inl = points[robust_inliers(points, k)]
    return np.percentile(inl, [clip, 100.0 - clip], axis=0)
