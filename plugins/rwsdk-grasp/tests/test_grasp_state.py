"""Grasp state from object motion and from pinch aperture, against the synthetic ground truth."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from grasp_testlib import canonical
from rwsdk_grasp import GraspStateObject, GraspStatePinch

import rwsdk
from rwsdk import errors
from rwsdk.conventions import make_pose
from rwsdk.synthetic import generate_pick_and_place

CASES = [
    pytest.param({}, id="right"),
    pytest.param({"side": "left"}, id="left"),
    pytest.param({"speed": 2.5}, id="fast"),
    pytest.param({"speed": 3.0, "side": "left", "grasp": "finger_only"}, id="fast-pinch-left"),
    pytest.param({"grasp": "finger_only", "object_size": (0.03, 0.03, 0.05)}, id="pinch"),
]


def holds(state) -> list[tuple[int, int]]:
    return [(s.start, s.end) for s in state.segments if s.label == "hold"]


@pytest.mark.parametrize("kw", CASES)
@pytest.mark.parametrize("seed", [0, 4])
def test_object_motion_recovers_grasp_and_release(kw, seed):
    demo = canonical(seed, **kw)
    side = demo.hands[0].side
    st = GraspStateObject().estimate(demo, side=side)
    g, r = demo.provenance["grasp_frame"], demo.provenance["release_frame"]
    (start, end), *rest = holds(st)
    assert not rest
    assert abs(start - g) <= 3 and abs(end - r) <= 3, ((start, end), (g, r))
    assert st.object == "box" and st.source == "object"
    assert st.closure[start:end].min() == 1.0 and st.closure[: max(start - 3, 0)].max() == 0.0
    assert ((st.closure >= 0) & (st.closure <= 1)).all()
    covered = sorted((s.start, s.end) for s in st.segments)
    assert covered[0][0] == 0 and covered[-1][1] == demo.num_frames
    assert all(a[1] == b[0] for a, b in itertools.pairwise(covered))


@pytest.mark.parametrize("kw", CASES)
def test_pinch_recovers_grasp_and_release(kw):
    demo = generate_pick_and_place(2, **kw)
    side = demo.hands[0].side
    st = GraspStatePinch().estimate(demo, side=side)
    g, r = demo.provenance["grasp_frame"], demo.provenance["release_frame"]
    (start, end), *rest = holds(st)
    assert not rest
    # the fingers close over the 0.3 s before g and open over the 0.3 s after r (9 frames at speed 1)
    assert abs(start - g) <= 5 and abs(end - r) <= 6, ((start, end), (g, r))


def test_object_moving_by_itself_is_not_held():
    demo = generate_pick_and_place(0)
    t = demo.timestamps
    # the box slides along the table on its own, near the hand, while the hand does its motion
    p = demo.objects[0].positions[0] + np.outer(np.sin(np.pi * t / t[-1]), [0.0, 0.1, 0.0])
    sliding = rwsdk.ObjectTrack("box", t, make_pose(np.eye(3), p))
    st = GraspStateObject().estimate(demo.replace(objects=(sliding,), segments=()), side="right")
    assert holds(st) == []


def test_static_object_is_not_held_and_far_object_is_an_error():
    demo = generate_pick_and_place(0)
    t = demo.timestamps
    static = rwsdk.ObjectTrack("box", t, np.repeat(demo.objects[0].poses[:1], len(t), axis=0))
    assert holds(GraspStateObject().estimate(demo.replace(objects=(static,), segments=()), side="right")) == []
    far = rwsdk.ObjectTrack("box", t, np.repeat(make_pose(np.eye(3), [3.0, 3.0, 0.0])[None], len(t), axis=0))
    with pytest.raises(errors.ValidationError, match="none near"):
        GraspStateObject().estimate(demo.replace(objects=(far,), segments=()), side="right")


def test_noisy_tracks_with_window():
    rng = np.random.default_rng(5)
    demo = generate_pick_and_place(1, keypoint_noise=0.002)
    box = demo.objects[0]
    jitter = box.poses.copy()
    jitter[:, :3, 3] += rng.normal(scale=0.001, size=(len(jitter), 3))
    noisy = demo.replace(objects=(rwsdk.ObjectTrack("box", demo.timestamps, jitter),))
    st = GraspStateObject().estimate(noisy, side="right", window=3, speed_on=0.05, speed_off=0.02, follow_tol=0.008)
    g, r = demo.provenance["grasp_frame"], demo.provenance["release_frame"]
    (start, end), *rest = holds(st)
    assert not rest and abs(start - g) <= 5 and abs(end - r) <= 5, ((start, end), (g, r))


def test_invalid_hand_frames_inside_the_hold():
    demo = generate_pick_and_place(0)
    h = demo.hands[0]
    valid = h.valid.copy()
    valid[60:63] = False
    kp = h.keypoints.copy()
    kp[60:63] = np.nan
    wp = h.wrist_pose.copy()
    wp[60:63] = np.nan
    gappy = demo.replace(hands=(rwsdk.HandTrack("right", h.timestamps, kp, valid=valid, wrist_pose=wp),))
    for est in (GraspStateObject(), GraspStatePinch()):
        st = est.estimate(gappy, side="right")
        assert len(holds(st)) == 1, est.name  # a 3-frame gap (0.1 s) does not split the hold
        assert np.isnan(st.signal[61])


def test_typed_errors():
    demo = generate_pick_and_place(0)
    with pytest.raises(errors.ValidationError, match="left"):
        GraspStateObject().estimate(demo, side="left")
    with pytest.raises(errors.ValidationError, match="window"):
        GraspStateObject().estimate(demo, window=0)
    with pytest.raises(errors.ValidationError, match="speed_threshold"):
        GraspStateObject().estimate(demo, speed_threshold=0.1)
    with pytest.raises(errors.ValidationError, match="contact_radius"):
        GraspStateObject().estimate(demo, contact_radius=-0.01)
    # min_travel is an option (it was documented and refused): a huge one drops the hold
    assert [x.label for x in GraspStateObject().estimate(demo, min_travel=5.0).segments] == ["open"]
    with pytest.raises(errors.ValidationError, match="close_below"):
        GraspStatePinch().estimate(demo, close_below=0.6, open_above=0.5)
    with pytest.raises(errors.ValidationError, match="min_hold"):
        GraspStatePinch().estimate(demo, min_hold=-1.0)
