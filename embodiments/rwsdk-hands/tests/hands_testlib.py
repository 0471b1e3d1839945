"""Shared helpers of the rwsdk-hands tests (imported by name; never ``from conftest import``)."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments import load_spec
from rwsdk.embodiments.hand import HandEmbodiment
from rwsdk_hands import load_embodiment, robot_ids, robots_dir

DATA = Path(__file__).parent / "data" / "mediapipe_right_hand" / "right_hand_keypoints.npy"
HAND_IDS = tuple(r for r in robot_ids() if load_spec(robots_dir() / r).kind == "hand")  # the composites are kind arm+hand
HANDS = tuple(sorted(f"{r}-{side}" for r in HAND_IDS for side in load_spec(robots_dir() / r).sides))
RIGHT_HANDS = tuple(n for n in HANDS if n.endswith("-right"))


@functools.cache
def _load(name: str) -> HandEmbodiment | str:
    from rwsdk.errors import MissingDependencyError

    emb = load_embodiment(name)
    try:
        _ = emb.kinematics
    except MissingDependencyError as exc:  # the wheel shipping the model file is not installed
        return str(exc)
    return emb


def embodiment(name: str) -> HandEmbodiment:
    """One embodiment per session (model loaded once); skips when its model wheel is not installed."""
    import pytest

    emb = _load(name)
    if isinstance(emb, str):
        pytest.skip(f"{name}: {emb}")
    return emb


@functools.cache
def sample_demo():
    import rwsdk

    return rwsdk.load_demo(DATA, reader="mediapipe")


def synthetic_local(emb: HandEmbodiment, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Wrist-frame human keypoints (T, 21, 3) [m] whose scaled mapped points are the robot's points at ``q`` (T, n).

    Keypoints 0, 5, 9 are set so that the keypoint-estimated wrist frame is the identity (index MCP on the
    thumb side: +y for a right hand, -y for a left one, whose wrist y axis points to the little finger).
    """
    sd, s = emb.side_spec, emb.spec.scaling
    R, W = sd.wrist[:3, :3], sd.wrist[:3, 3]
    pts = emb.points(q)
    local = np.zeros((len(q), 21, 3))
    local[:, 9] = [0.0, 0.0, 0.09]
    local[:, 5] = [0.0, 0.02 if emb.side == "right" else -0.02, 0.085]
    for i, p in enumerate(sd.points):
        local[:, p.keypoint] = np.einsum("ji,tj->ti", R, pts[:, i] - W) / s
    return local


def contact_hysteresis(gap: np.ndarray, on: float = 0.010, off: float = 0.015) -> np.ndarray:
    """(T, F) contact from signed gaps (T, F) [m] as the docs state it: a tip enters below ``on``, leaves above
    ``off``. Written out here, not imported from rwsdk, so the contact tests measure against an independent rule."""
    mask = np.zeros(gap.shape, dtype=bool)
    for f in range(gap.shape[1]):
        state = False
        for t in range(gap.shape[0]):
            state = gap[t, f] <= off if state else gap[t, f] < on
            mask[t, f] = state
    return mask
