"""Real recordings for the hand, humanoid and arm + hand kinds, cut to a few frames so the tests stay fast."""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import numpy as np

import rwsdk

REPO = Path(__file__).resolve().parents[3]
SOURCES = {
    "hand": REPO / "rwsdk" / "samples" / "mediapipe_right_hand" / "right_hand_keypoints.npy",  # MediaPipe, right hand
    "body": REPO / "tests" / "data" / "bvh_cmu" / "131_01.bvh",  # CMU mocap, BVH body
}
KINDS = {"allegro-right": "hand", "g1": "body", "ur5e-inspire-right": "hand"}  # embodiment -> the recording it takes


RATE = 30.0  # [Hz] both recordings are played at it (the sample's rate; the BVH's 120 Hz, one frame in 4): one LeRobot rate


@functools.cache
def kind_demo(source: str, frames: int = 16) -> Any:
    """The ``source`` recording (``"hand"`` / ``"body"``, world frame): its first ``frames`` samples at :data:`RATE`."""
    from rwsdk.core.resample import resample_demo

    full = rwsdk.load_demo(SOURCES[source])
    t = full.timestamps[0] + np.arange(frames) / RATE
    return resample_demo(full, t, t)


@functools.cache
def kind_episode_parts(embodiment: str) -> tuple[Any, Any]:
    """(canonical demo, trajectory) of ``embodiment`` on its recording."""
    demo = rwsdk.canonicalize(kind_demo(KINDS[embodiment]))[0]
    return demo, rwsdk.retarget(demo, embodiment)
