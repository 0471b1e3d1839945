"""Place MediaPipe's hand-centred metric landmarks in the camera frame.

Camera frame: OpenCV convention, x right, y down, z along the optical axis [m]. MediaPipe's world
landmarks have axes parallel to the camera's, origin at the hand's centre, and a metric scale
learned from the model's training hands; only the translation is unknown. Two ways to find it:

- :func:`translation_from_intrinsics`: least squares over the 21 points of the pinhole equations
  ``u = fx (X + tx) / (Z + tz) + cx`` (linear in t after multiplying out). The depth it gives is
  only as right as MediaPipe's hand size is for this person (scale assumption).
- :func:`translation_from_depth`: the distance from the depth read at the palm keypoints (the
  wrist and the index, middle, ring and pinky MCPs), the lateral position from the image. Depth
  is measured on the skin, the keypoints sit inside the hand: expect a bias of about 1 cm in z.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

PALM = (0, 5, 9, 13, 17)
DEPTH_WINDOW_PX = 2
"""Half size of the square window whose median valid depth is read at a keypoint."""


def pixels(image_landmarks: NDArray[np.float64], width: int, height: int) -> NDArray[np.float64]:
    """Normalised image landmarks (..., 21, 3) -> pixel coordinates (..., 21, 2) [px]."""
    return image_landmarks[..., :2] * np.array([width, height], dtype=float)


def translation_from_intrinsics(rel: NDArray[np.float64], uv: NDArray[np.float64], K: NDArray[np.float64]) -> NDArray[np.float64]:
    """Camera-frame position (T, 3) [m] of the points' origin.

    Args:
        rel: (T, 21, 3) [m] landmarks relative to their origin (camera axes).
        uv: (T, 21, 2) [px] their image positions.
        K: (3, 3) intrinsics [px].
    Returns NaN rows where ``rel`` or ``uv`` has NaN.
    """
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    a = (uv[..., 0] - cx) / fx
    b = (uv[..., 1] - cy) / fy
    out = np.full((len(rel), 3), np.nan)
    for t in np.flatnonzero(np.isfinite(rel).all(axis=(1, 2)) & np.isfinite(uv).all(axis=(1, 2))):
        n = rel.shape[1]
        A = np.zeros((2 * n, 3))
        A[:n, 0], A[:n, 2] = 1.0, -a[t]
        A[n:, 1], A[n:, 2] = 1.0, -b[t]
        y = np.concatenate([a[t] * rel[t, :, 2] - rel[t, :, 0], b[t] * rel[t, :, 2] - rel[t, :, 1]])
        out[t] = np.linalg.lstsq(A, y, rcond=None)[0]
    return out


def _depth_at(depth: NDArray[np.float64], u: float, v: float) -> float:
    h, w = depth.shape
    iu, iv = round(u), round(v)
    if not (0 <= iu < w and 0 <= iv < h):
        return np.nan
    r = DEPTH_WINDOW_PX
    win = depth[max(iv - r, 0) : iv + r + 1, max(iu - r, 0) : iu + r + 1]
    win = win[np.isfinite(win) & (win > 0)]
    return float(np.median(win)) if win.size else np.nan


def translation_from_depth(
    rel: NDArray[np.float64], uv: NDArray[np.float64], K: NDArray[np.float64], depth: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Camera-frame position (T, 3) [m] of the points' origin from depth maps (T, H, W) [m].

    t_z is the median over the palm keypoints of (depth at the keypoint's pixel - its relative z);
    t_x, t_y then follow in closed form from the pinhole equations of all 21 points at that t_z,
    so the lateral placement comes from the image and the distance from the sensor. Depth <= 0
    or non-finite counts as missing; a frame with no depth at any palm keypoint gets a NaN row
    (the caller marks it invalid).
    """
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    out = np.full((len(rel), 3), np.nan)
    for t in np.flatnonzero(np.isfinite(rel).all(axis=(1, 2)) & np.isfinite(uv).all(axis=(1, 2))):
        d = np.array([_depth_at(depth[t], uv[t, k, 0], uv[t, k, 1]) for k in PALM])
        ok = np.isfinite(d)
        if not ok.any():
            continue
        tz = float(np.median(d[ok] - rel[t, list(PALM), 2][ok]))
        z = rel[t, :, 2] + tz
        tx = np.mean((uv[t, :, 0] - cx) / fx * z - rel[t, :, 0])
        ty = np.mean((uv[t, :, 1] - cy) / fy * z - rel[t, :, 1])
        out[t] = (tx, ty, tz)
    return out
