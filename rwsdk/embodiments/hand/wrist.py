"""Wrist frames estimated from the 21 keypoints, and keypoints expressed in them.

The rwsdk wrist frame (MANO convention for a right hand): origin at the wrist keypoint, z towards
the middle-finger MCP (keypoint 9), the index MCP (keypoint 5) in the y-z plane, x the palm normal
(the side the fingers flex to). For a right hand y points to the thumb side; a left hand is the
mirror image, so there y = z x x points to the little-finger side. Spec ``wrist_rotation``
matrices are written against this frame.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import normalize


def wrist_frames(keypoints: NDArray[np.float64], side: str) -> NDArray[np.float64]:
    """(T, 4, 4) wrist poses in the keypoints' frame from ``keypoints`` (T, 21, 3) [m].

    Rows with NaN keypoints give NaN poses.
    """
    kp = np.asarray(keypoints, dtype=float)
    z = normalize(kp[:, 9] - kp[:, 0])
    a = kp[:, 5] - kp[:, 0]  # wrist -> index MCP: towards the thumb side of z on either hand
    t = normalize(a - np.einsum("ti,ti->t", a, z)[:, None] * z)
    if side == "right":
        y = t
        x = np.cross(y, z)
    else:
        x = np.cross(z, t)
        y = np.cross(z, x)
    T = np.zeros((len(kp), 4, 4))
    T[:, :3, 0], T[:, :3, 1], T[:, :3, 2], T[:, :3, 3] = x, y, z, kp[:, 0]
    T[:, 3, 3] = 1.0
    return T


def in_wrist_frame(keypoints: NDArray[np.float64], frames: NDArray[np.float64]) -> NDArray[np.float64]:
    """``keypoints`` (T, 21, 3) expressed in ``frames`` (T, 4, 4): (T, 21, 3) [m]."""
    R, p = frames[:, :3, :3], frames[:, :3, 3]
    return np.einsum("tji,tkj->tki", R, keypoints - p[:, None, :])
