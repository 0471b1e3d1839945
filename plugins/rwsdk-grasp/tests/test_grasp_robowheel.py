"""The combined estimator the arms call, through the entry-point registry."""

from __future__ import annotations

import numpy as np
import pytest
from grasp_testlib import canonical

import rwsdk
from rwsdk import errors
from rwsdk.synthetic import generate_pick_and_place


def estimator():
    return rwsdk.get_plugin("estimator", "robowheel_grasp")


def test_all_entry_points_load_from_this_distribution():
    recs = {r.name: r for r in rwsdk.list_plugins("estimator")}
    for name in ("gripper_pose", "grasp_state_object", "grasp_state_pinch", "robowheel_grasp"):
        assert rwsdk.get_plugin("estimator", name).name == name
        assert recs[name].distribution == "rwsdk-grasp"


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("grasp", ["whole_hand", "finger_only"])
def test_grasp_action_on_canonical_demo(side, grasp):
    demo = canonical(3, side=side, grasp=grasp)
    a = estimator().estimate(demo, side=side)
    assert isinstance(a, rwsdk.GraspAction) and a.frame == "canonical" and a.side == side
    assert a.valid.all() and a.num_frames == demo.num_frames
    g, r = demo.provenance["grasp_frame"], demo.provenance["release_frame"]
    hold = [s for s in a.segments if s.label == "hold"]
    assert len(hold) == 1 and abs(hold[0].start - g) <= 3 and abs(hold[0].end - r) <= 3 and hold[0].object == "box"
    assert a.closure[g + 3 : r - 3].min() == 1.0 and a.closure[0] == 0.0 and a.closure[-1] == 0.0
    code = rwsdk.GESTURES.index(grasp)
    assert (a.gesture[g:r] == code).all() and a.gesture[0] == 0
    R = a.ee_poses[:, :3, :3]
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)


def test_world_and_canonical_agree():
    world = generate_pick_and_place(2)
    canon, frame = rwsdk.canonicalize(world)
    aw, ac = estimator().estimate(world), estimator().estimate(canon)
    assert aw.frame == "world"
    np.testing.assert_allclose(frame.T_canonical_world @ aw.ee_poses, ac.ee_poses, atol=1e-10)
    np.testing.assert_array_equal(aw.closure, ac.closure)
    np.testing.assert_array_equal(aw.gesture, ac.gesture)


def test_pinch_state_without_object_and_determinism():
    demo = generate_pick_and_place(0)
    bare = demo.replace(objects=(), segments=())
    a1, a2 = estimator().estimate(bare), estimator().estimate(bare)
    np.testing.assert_array_equal(a1.ee_poses, a2.ee_poses)
    np.testing.assert_array_equal(a1.closure, a2.closure)
    hold = [s for s in a1.segments if s.label == "hold"]
    assert len(hold) == 1 and hold[0].object is None
    forced = estimator().estimate(demo, state="pinch")
    np.testing.assert_array_equal(forced.closure, a1.closure)


def test_invalid_frames_stay_invalid():
    demo = generate_pick_and_place(0)
    h = demo.hands[0]
    valid = h.valid.copy()
    valid[20:25] = False
    kp = h.keypoints.copy()
    kp[20:25] = np.nan
    gappy = demo.replace(hands=(rwsdk.HandTrack("right", h.timestamps, kp, valid=valid),))
    a = estimator().estimate(gappy)
    np.testing.assert_array_equal(a.valid, valid)
    assert np.isnan(a.ee_poses[20:25, :3]).all() and np.isfinite(a.ee_poses[valid]).all()


def test_typed_errors():
    demo = generate_pick_and_place(0)
    with pytest.raises(errors.ValidationError, match="left"):
        estimator().estimate(demo, side="left")
    with pytest.raises(errors.ValidationError, match="side"):
        estimator().estimate(demo, side="middle")
    h = demo.hands[0]
    none_valid = demo.replace(
        hands=(rwsdk.HandTrack("right", h.timestamps, np.full_like(h.keypoints, np.nan), valid=np.zeros(demo.num_frames, bool)),)
    )
    with pytest.raises(errors.ValidationError, match="at least one frame"):
        estimator().estimate(none_valid)
    cam = rwsdk.HOIDemo(demo.timestamps, hands=demo.hands, frame="camera")
    with pytest.raises(errors.FrameMismatchError):
        estimator().estimate(cam)
    with pytest.raises(errors.ValidationError, match="bogus"):
        estimator().estimate(demo, bogus=1)
    with pytest.raises(errors.ValidationError, match="close_below"):
        estimator().estimate(demo, close_below=0.3)  # a pinch option while the object state is used
    with pytest.raises(errors.ValidationError, match="gesture"):
        estimator().estimate(demo, gesture="claw")
    with pytest.raises(errors.ValidationError, match="state"):
        estimator().estimate(demo, state="psychic")
