"""Paths and small helpers shared by the rwsdk-mediapipe tests (imported by name, not from conftest)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

DATA = Path(__file__).parent / "data" / "hand_video"
CLIP = DATA / "right_hand_clip.mp4"
"""81 frames, 640x360, 30 fps: 75 real frames of a right hand, then 6 black frames."""
CLIP_REF = DATA / "right_hand_keypoints_first75.npy"
ZERO_FRAMES = DATA / "zero_frames.avi"
HAND_FRAMES = 75
CLIP_FRAMES = 81
CLIP_SIZE = (640, 360)


def clip_intrinsics(f: float = 500.0) -> np.ndarray:
    """A pinhole K [px] for the clip (centre at the image centre)."""
    w, h = CLIP_SIZE
    return np.array([[f, 0.0, w / 2], [0.0, f, h / 2], [0.0, 0.0, 1.0]])


def project(K: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Camera-frame points (..., 3) [m] -> pixels (..., 2)."""
    uvw = p @ K.T
    return uvw[..., :2] / uvw[..., 2:3]
