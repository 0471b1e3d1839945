"""The estimators on real recordings: the 621-frame MediaPipe hand and the HOT3D excerpt."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from grasp_testlib import rotation_steps

import rwsdk
from rwsdk.synthetic import real_hand_shapes

HOT3D = Path(__file__).resolve().parents[3] / "tests" / "data" / "hot3d"


def mediapipe_demo() -> rwsdk.HOIDemo:
    kp = real_hand_shapes()
    t = np.arange(len(kp)) / 30.0
    return rwsdk.HOIDemo(t, hands=(rwsdk.HandTrack("right", t, kp),), provenance={"source": "rwsdk sample"})


def test_real_hand_gestures_and_pinch_state():
    a = rwsdk.get_plugin("estimator", "robowheel_grasp").estimate(mediapipe_demo())
    assert a.valid.all()
    # one finger-only block: the thumb-index pinch of frames 309-333 (the labelling rule's block)
    fo = np.flatnonzero(a.gesture == 1)
    assert len(fo) > 20 and fo.min() >= 305 and fo.max() <= 336
    assert np.count_nonzero(np.diff(a.gesture)) == 2
    holds = [(s.start, s.end) for s in a.segments if s.label == "hold"]
    # pinch state closes for the two fists (thumb on the index) and the pinch, nowhere else
    assert len(holds) == 3 and all(any(a0 <= f < b0 for a0, b0 in holds) for f in (260, 320, 615))
    assert a.closure[:240].max() == 0.0 and a.closure[350:590].max() == 0.0


@pytest.fixture(scope="module")
def hot3d() -> rwsdk.HOIDemo:
    if not (HOT3D / "P0003_c701bd11").is_dir():
        pytest.skip(f"HOT3D excerpt not found at {HOT3D}")
    names = {r.name for r in rwsdk.list_plugins("reader")}
    if "hot3d" not in names:
        pytest.skip("the hot3d reader (rwsdk-readers) is not installed")
    return rwsdk.load_demo(HOT3D / "P0003_c701bd11", reader="hot3d", object_library=HOT3D / "object_library")


def test_hot3d_excerpt(hot3d):
    canon, _ = rwsdk.canonicalize(hot3d)
    est = rwsdk.get_plugin("estimator", "robowheel_grasp")
    left = est.estimate(canon, side="left")
    # the coffee pot near the left hand only jitters with it (~1 cm): no carry, gripper stays open
    assert [s.label for s in left.segments] == ["open"] and left.segments[0].object == "coffee_pot"
    assert left.closure.max() == 0.0
    for side in ("left", "right"):
        a = est.estimate(canon, side=side)
        assert a.valid.all() and a.frame == "canonical"
        R = a.ee_poses[:, :3, :3]
        np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
        assert rotation_steps(a.ee_poses).max() < 0.2  # real tracked hands give a smooth gripper
