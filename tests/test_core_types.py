"""Construction-time validation of the core types: every bad input is a typed error naming the field."""

from __future__ import annotations

import numpy as np
import pytest

import rwsdk
from rwsdk import errors
from rwsdk.conventions import make_pose


def test_handtrack_rejects_nan_on_valid_frame_and_names_the_frame(rng):
    t = np.arange(6) / 30.0
    kp = rng.normal(size=(6, 21, 3))
    kp[3, 7, 1] = np.nan
    with pytest.raises(errors.NonFiniteError) as ei:
        rwsdk.HandTrack("right", t, kp)
    assert ei.value.frame_index == 3
    assert "HandTrack(right).keypoints" in str(ei.value)


def test_handtrack_keeps_missing_frames_missing(rng):
    t = np.arange(6) / 30.0
    kp = rng.normal(size=(6, 21, 3))
    kp[2] = np.nan
    valid = np.ones(6, bool)
    valid[2] = False
    h = rwsdk.HandTrack("left", t, kp, valid=valid)
    assert h.num_valid == 5
    assert np.isnan(h.keypoints[2]).all()
    assert h.confidence[2] == 0.0 and h.confidence[0] == 1.0


def test_keypoint_valid_mask_allows_partial_hands(rng):
    t = np.arange(3) / 10.0
    kp = np.full((3, 21, 3), np.nan)
    kp[:, 0] = rng.normal(size=(3, 3))
    kv = np.zeros((3, 21), bool)
    kv[:, 0] = True
    h = rwsdk.HandTrack("right", t, kp, keypoint_valid=kv)
    assert h.num_valid == 3 and not h.complete.any()
    kv[1, 5] = True  # claims a keypoint that is NaN
    with pytest.raises(errors.NonFiniteError):
        rwsdk.HandTrack("right", t, kp, keypoint_valid=kv)


@pytest.mark.parametrize(
    ("kw", "error"),
    [
        ({"keypoints": np.zeros((5, 20, 3))}, errors.ShapeError),
        ({"keypoints": np.zeros((4, 21, 3))}, errors.LengthMismatchError),
        ({"timestamps": np.array([0.0, 0.1, 0.1, 0.2, 0.3])}, errors.TimestampError),
        ({"side": "middle"}, errors.ValidationError),
        ({"confidence": np.full(5, 1.5)}, errors.ShapeError),
        ({"wrist_pose": np.tile(np.diag([1.0, 1.0, -1.0, 1.0]), (5, 1, 1))}, errors.RotationError),
    ],
    ids=["wrong-keypoint-count", "length-mismatch", "repeated-timestamp", "bad-side", "confidence-out-of-range", "reflection"],
)
def test_handtrack_bad_inputs(kw, error):
    base = {"side": "right", "timestamps": np.arange(5) / 30.0, "keypoints": np.zeros((5, 21, 3))}
    base.update(kw)
    with pytest.raises(error):
        rwsdk.HandTrack(**base)


def test_core_arrays_are_immutable_copies(rng):
    t = np.arange(4) / 30.0
    kp = rng.normal(size=(4, 21, 3))
    h = rwsdk.HandTrack("right", t, kp)
    kp[0, 0, 0] = 99.0
    assert h.keypoints[0, 0, 0] != 99.0
    with pytest.raises(ValueError):
        h.keypoints[0, 0, 0] = 1.0
    with pytest.raises(AttributeError):
        h.side = "left"  # type: ignore[misc]


def test_objecttrack_pose_validation_names_first_bad_frame():
    t = np.arange(4) / 30.0
    poses = np.tile(np.eye(4), (4, 1, 1))
    poses[2, :3, :3] *= 1.01  # not orthonormal
    with pytest.raises(errors.RotationError) as ei:
        rwsdk.ObjectTrack("mug", t, poses)
    assert ei.value.frame_index == 2
    poses[2] = np.eye(4)
    poses[1, 3, 0] = 0.5
    with pytest.raises(errors.RotationError, match="last row"):
        rwsdk.ObjectTrack("mug", t, poses)


def test_invalid_object_frames_may_be_nan():
    t = np.arange(3) / 30.0
    poses = np.tile(np.eye(4), (3, 1, 1))
    poses[1] = np.nan
    o = rwsdk.ObjectTrack("mug", t, poses, valid=[True, False, True])
    assert int(o.valid.sum()) == 2
    with pytest.raises(errors.NonFiniteError):
        rwsdk.ObjectTrack("mug", t, poses)


def test_demo_rejects_misaligned_tracks_and_duplicates(rng):
    t = np.arange(5) / 30.0
    h = rwsdk.HandTrack("right", t, rng.normal(size=(5, 21, 3)))
    h2 = rwsdk.HandTrack("right", t + 1.0, rng.normal(size=(5, 21, 3)))
    with pytest.raises(errors.TimestampError):
        rwsdk.HOIDemo(t, (h2,))
    with pytest.raises(errors.ValidationError, match="one track per side"):
        rwsdk.HOIDemo(t, (h, h))
    with pytest.raises(errors.ValidationError, match="T_canonical_world"):
        rwsdk.HOIDemo(t, (h,), frame="canonical")
    with pytest.raises(errors.ValidationError, match="end <= 5"):
        rwsdk.HOIDemo(t, (h,), segments=(rwsdk.Segment("hold", 2, 9, "right"),))


def test_demo_properties(rng):
    from core_fixtures import make_demo

    d = make_demo(rng, T=31)
    assert d.num_frames == 31
    assert d.duration == pytest.approx(1.0)
    assert d.fps == pytest.approx(30.0)
    assert d.hand("right").side == "right"
    with pytest.raises(errors.ValidationError, match="'left'"):
        d.hand("left")


def test_body_track_validation(rng):
    t = np.arange(4) / 120.0
    with pytest.raises(errors.ValidationError, match="duplicates"):
        rwsdk.BodyTrack(("a", "a"), t, rng.normal(size=(4, 2, 3)))
    with pytest.raises(errors.ShapeError):
        rwsdk.BodyTrack(("a", "b"), t, rng.normal(size=(4, 3, 3)))
    b = rwsdk.BodyTrack(("hip", "knee"), t, rng.normal(size=(4, 2, 3)), parents=(-1, 0))
    assert b.joint("knee").shape == (4, 3)
    with pytest.raises(errors.ValidationError):
        rwsdk.BodyTrack(("hip", "knee"), t, rng.normal(size=(4, 2, 3)), parents=(-1, 5))


def test_grasp_action_and_trajectory_validation(rng):
    t = np.arange(4) / 30.0
    poses = np.tile(make_pose(np.eye(3), [0.1, 0.2, 0.3]), (4, 1, 1))
    g = rwsdk.GraspAction("right", t, poses, closure=[0, 0.5, 1, 1], gesture=[0, 0, 1, 1])
    assert g.num_frames == 4
    with pytest.raises(errors.ShapeError, match="closure"):
        rwsdk.GraspAction("right", t, poses, closure=[0, 0.5, 1.2, 1])
    with pytest.raises(errors.ValidationError, match="gesture"):
        rwsdk.GraspAction("right", t, poses, closure=np.zeros(4), gesture=[0, 2, 0, 0])
    tr = rwsdk.RobotTrajectory("arm", ("j1", "j2"), t, rng.normal(size=(4, 2)))
    assert tr.converged.all() and not tr.limit_violation.any()
    assert np.isnan(tr.pos_residual).all()
    q = rng.normal(size=(4, 2))
    q[1, 1] = np.inf
    with pytest.raises(errors.NonFiniteError, match=r"RobotTrajectory\(arm\).q"):
        rwsdk.RobotTrajectory("arm", ("j1", "j2"), t, q)
