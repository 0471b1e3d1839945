"""Canonical action space: construction, equivariance, exact inversion and fallbacks."""

from __future__ import annotations

import numpy as np
import pytest
from core_fixtures import make_demo
from hypothesis import given, settings
from hypothesis import strategies as st

import rwsdk
from rwsdk import errors
from rwsdk.canonical import build_canonical_frame
from rwsdk.conventions import WRIST, make_pose
from rwsdk.core.frame import transform_demo


def yaw(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def test_axes_follow_the_approach(rng):
    demo = make_demo(rng)
    canon, frame = rwsdk.canonicalize(demo)
    assert frame.method == "approach" and frame.dominant_hand == "right" and frame.object == "box"
    R = frame.T_world_canonical[:3, :3]
    np.testing.assert_allclose(R[:, 2], [0, 0, 1], atol=1e-12)  # z up
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    # approach direction: from the start towards the object, horizontally (make_demo moves +x+y)
    d = np.array([0.3, 0.25, 0.0]) / np.hypot(0.3, 0.25)
    assert R[:, 1] @ d > 0.99
    # origin: the object at the salient frame sits at 0
    obj = canon.object("box")
    np.testing.assert_allclose(obj.positions[frame.origin_frame], 0.0, atol=1e-12)
    # the wrist approaches along +y in A: its y grows towards the object
    w = canon.hand("right").keypoints[: frame.origin_frame + 1, WRIST]
    assert w[0, 1] < -0.2 and abs(w[0, 0]) < 0.02


@settings(max_examples=40, deadline=None)
@given(st.floats(-np.pi, np.pi), st.floats(-2, 2), st.floats(-2, 2), st.floats(-1, 1), st.integers(0, 2**31 - 1))
def test_canonical_demo_is_invariant_to_world_yaw_and_translation(theta, tx, ty, tz, seed):
    demo = make_demo(np.random.default_rng(seed))
    T = make_pose(yaw(theta), [tx, ty, tz])
    moved = transform_demo(demo, T, "world", None)
    a, _ = rwsdk.canonicalize(demo)
    b, _ = rwsdk.canonicalize(moved)
    np.testing.assert_allclose(a.hand("right").keypoints, b.hand("right").keypoints, atol=1e-9)
    np.testing.assert_allclose(a.object("box").poses, b.object("box").poses, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.booleans())
def test_decanonicalize_inverts_canonicalize(seed, with_object):
    demo = make_demo(np.random.default_rng(seed), with_object=with_object)
    canon, _ = rwsdk.canonicalize(demo)
    back = rwsdk.decanonicalize(canon)
    assert back.frame == "world" and back.T_canonical_world is None
    np.testing.assert_allclose(back.hand("right").keypoints, demo.hand("right").keypoints, atol=1e-12)
    np.testing.assert_allclose(back.hand("right").wrist_pose, demo.hand("right").wrist_pose, atol=1e-12)
    for o, o2 in zip(demo.objects, back.objects):
        np.testing.assert_allclose(o2.poses, o.poses, atol=1e-12)
    assert "canonical_frame" in canon.provenance and "canonical_frame" not in back.provenance


def test_missing_frames_stay_missing_through_the_round_trip(rng):
    demo = make_demo(rng)
    h = demo.hand("right")
    kp = h.keypoints.copy()
    kp[5:8] = np.nan
    valid = h.valid.copy()
    valid[5:8] = False
    wp = h.wrist_pose.copy()
    wp[5:8] = np.nan
    demo = demo.replace(hands=(rwsdk.HandTrack("right", h.timestamps, kp, valid=valid, wrist_pose=wp),))
    canon, _ = rwsdk.canonicalize(demo)
    assert np.isnan(canon.hand("right").keypoints[5:8]).all()
    assert not canon.hand("right").valid[5:8].any()


def test_no_object_falls_back_to_hand_motion(rng):
    demo = make_demo(rng, with_object=False)
    _, frame = rwsdk.canonicalize(demo)
    assert frame.method == "hand_motion" and frame.object is None
    np.testing.assert_allclose(frame.T_canonical_world[:3, :3][2], [0, 0, 1], atol=1e-12)


def test_static_hand_without_object_uses_world_heading():
    t = np.arange(10) / 30.0
    kp = np.tile(np.random.default_rng(0).normal(scale=0.05, size=(1, 21, 3)), (10, 1, 1))
    demo = rwsdk.HOIDemo(t, (rwsdk.HandTrack("left", t, kp),))
    _, frame = rwsdk.canonicalize(demo)
    assert frame.method == "world_heading"
    np.testing.assert_allclose(frame.approach_world, [0, 1, 0])


def test_vertical_approach_is_detected_and_falls_back(rng):
    t = np.arange(30) / 30.0
    obj = np.array([0.2, 0.1, 0.0])
    wrist = obj + np.c_[np.zeros(30), np.zeros(30), np.linspace(0.4, 0.02, 30)]  # straight down
    kp = wrist[:, None] + rng.normal(scale=0.03, size=(1, 21, 3))
    kp[:, 0] = wrist
    demo = rwsdk.HOIDemo(
        t, (rwsdk.HandTrack("right", t, kp),), (rwsdk.ObjectTrack("cube", t, np.tile(make_pose(np.eye(3), obj), (30, 1, 1))),)
    )
    frame = build_canonical_frame(demo)
    assert frame.method in ("hand_motion", "world_heading")  # never a meaningless horizontal axis
    np.testing.assert_allclose(frame.T_world_canonical[:3, 3], obj, atol=1e-12)


def test_body_lateral_vector_sets_x(rng):
    t = np.arange(8) / 120.0
    names = ("Hips", "LeftUpLeg", "RightUpLeg", "LeftArm", "RightArm", "Head")
    # person facing world -x: their right side is world +y
    base = np.array([[0, 0, 1.0], [0, -0.1, 0.95], [0, 0.1, 0.95], [0, -0.2, 1.45], [0, 0.2, 1.45], [0, 0, 1.7]])
    pos = base[None] + rng.normal(scale=1e-3, size=(8, 6, 3))
    demo = rwsdk.HOIDemo(t, body=rwsdk.BodyTrack(names, t, pos))
    canon, frame = rwsdk.canonicalize(demo)
    assert frame.method == "body"
    R = frame.T_world_canonical[:3, :3]
    assert R[:, 0] @ [0, 1, 0] > 0.999  # x = lateral (left -> right)
    assert R[:, 1] @ [-1, 0, 0] > 0.999  # y = forward
    assert canon.body.positions[0, :, 2].min() == pytest.approx(0.0, abs=1e-9)  # origin on the floor


def test_empty_demo_raises_typed_error():
    t = np.arange(3) / 30.0
    kp = np.full((3, 21, 3), np.nan)
    demo = rwsdk.HOIDemo(t, (rwsdk.HandTrack("right", t, kp, valid=np.zeros(3, bool)),))
    with pytest.raises(errors.CanonicalFrameError):
        rwsdk.canonicalize(demo)


def test_frame_preconditions(rng):
    demo = make_demo(rng)
    canon, _ = rwsdk.canonicalize(demo)
    with pytest.raises(errors.FrameMismatchError):
        rwsdk.canonicalize(canon)
    with pytest.raises(errors.FrameMismatchError):
        rwsdk.decanonicalize(demo)


def test_camera_frame_demo_is_lifted_with_per_frame_extrinsics(rng):
    world = make_demo(rng)
    T = world.num_frames
    T_wc = np.stack([make_pose(yaw(0.01 * i), [0.1 * i, 0, 1.5]) for i in range(T)])
    T_cw = np.linalg.inv(T_wc)
    cam_demo = transform_demo(world, T_cw, "camera", None).replace(camera=rwsdk.Camera(np.eye(3), T_wc))
    with pytest.raises(errors.CanonicalFrameError):
        rwsdk.lift_to_world(cam_demo.replace(camera=None))
    lifted = rwsdk.lift_to_world(cam_demo)
    np.testing.assert_allclose(lifted.hand("right").keypoints, world.hand("right").keypoints, atol=1e-9)
    _, fa = rwsdk.canonicalize(world)
    _, fb = rwsdk.canonicalize(cam_demo)
    np.testing.assert_allclose(fa.T_canonical_world, fb.T_canonical_world, atol=1e-9)
