"""RobotTrajectory.objects: the demo's objects carried on the trajectory's clock."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import rwsdk
from rwsdk import errors
from rwsdk.conventions import make_pose


def _box(t: np.ndarray, name: str = "box") -> rwsdk.ObjectTrack:
    p = np.stack([0.3 + 0.1 * t, np.zeros_like(t), 0.8 + 0 * t], axis=1)
    return rwsdk.ObjectTrack(name, t, make_pose(np.eye(3), p), scale=0.5)


def _traj(t: np.ndarray, objects=()) -> rwsdk.RobotTrajectory:
    return rwsdk.RobotTrajectory("arm", ("j1", "j2"), t, np.zeros((len(t), 2)), objects=objects)


def test_objects_default_empty_and_kept_as_tuple():
    t = np.arange(5) / 30.0
    assert _traj(t).objects == ()
    tr = _traj(t, [_box(t), _box(t, "lid")])
    assert isinstance(tr.objects, tuple) and [o.name for o in tr.objects] == ["box", "lid"]
    moved = dataclasses.replace(tr, q=np.ones((5, 2)))
    assert moved.objects == tr.objects


def test_objects_must_share_the_clock_and_have_unique_names():
    t = np.arange(5) / 30.0
    with pytest.raises(errors.ValidationError, match=r"objects\[0\]\(box\).timestamps.*5 frames"):
        _traj(t, (_box(t[:4]),))
    with pytest.raises(errors.ValidationError, match=r"objects\[0\]\(box\).timestamps.*off by"):
        _traj(t, (_box(t + 0.01),))
    with pytest.raises(errors.ValidationError, match="unique object names"):
        _traj(t, (_box(t), _box(t)))
    with pytest.raises(errors.ValidationError, match=r"objects\[1\].*ObjectTrack"):
        _traj(t, (_box(t), "box"))
    with pytest.raises(errors.ValidationError, match="tuple of ObjectTrack"):
        _traj(t, _box(t))


def test_with_objects_resamples_a_retimed_trajectory_with_slerp():
    from scipy.spatial.transform import Rotation

    t = np.arange(4) / 10.0
    R = Rotation.from_euler("z", np.array([0.0, 0.4, 0.8, 1.2])[:, None]).as_matrix()
    box = rwsdk.ObjectTrack("box", t, make_pose(R, np.stack([t, 0 * t, 0 * t], 1)), mesh="box.obj", scale=2.0)
    src = np.array([0.0, 0.05, 0.1, 0.15, 0.2, 0.3])  # a retimed arm: 6 frames playing the 4 demo frames
    tr = rwsdk.RobotTrajectory("arm", ("j",), np.arange(6) / 10.0, np.zeros((6, 1)), metadata={"source_time": src})
    out = rwsdk.core.trajectory.with_objects(tr, (box,)).objects[0]
    np.testing.assert_allclose(out.timestamps, tr.timestamps)
    np.testing.assert_allclose(out.poses[:, 0, 3], src, atol=1e-12)
    yaw = Rotation.from_matrix(out.poses[:, :3, :3]).as_euler("xyz")[:, 2]
    np.testing.assert_allclose(yaw, 4.0 * src, atol=1e-12)  # slerp of a constant-rate turn is exact
    assert (out.mesh, out.scale) == ("box.obj", 2.0) and out.valid.all()
    same = rwsdk.core.trajectory.with_objects(_traj(t), (box,)).objects[0]
    np.testing.assert_array_equal(same.poses, box.poses)


def test_with_objects_keeps_missing_frames_missing_and_refuses_times_off_the_clock():
    t = np.arange(4) / 10.0
    poses = make_pose(np.eye(3), np.stack([t, 0 * t, 0 * t], 1))
    poses[2] = np.nan
    box = rwsdk.ObjectTrack("box", t, poses, valid=[True, True, False, True])
    src = np.array([0.0, 0.1, 0.15, 0.3])
    tr = rwsdk.RobotTrajectory("arm", ("j",), t, np.zeros((4, 1)), metadata={"source_time": src})
    out = rwsdk.core.trajectory.with_objects(tr, (box,)).objects[0]
    assert out.valid.tolist() == [True, True, False, True] and np.isnan(out.poses[2]).all()
    late = rwsdk.RobotTrajectory("arm", ("j",), t, np.zeros((4, 1)), metadata={"source_time": src + 0.5})
    with pytest.raises(errors.ValidationError, match="objects\\[box\\] times"):
        rwsdk.core.trajectory.with_objects(late, (box,))


def test_retarget_gives_an_arm_trajectory_the_demo_objects_in_its_frame(rng):
    from core_fixtures import make_demo

    canon = rwsdk.canonicalize(make_demo(rng))[0]
    traj = rwsdk.retarget(canon, "panda")
    assert [o.name for o in traj.objects] == ["box"]
    np.testing.assert_array_equal(traj.objects[0].poses, canon.objects[0].poses)  # the arm works in the canonical frame
    np.testing.assert_array_equal(traj.objects[0].timestamps, traj.timestamps)
    assert rwsdk.retarget(canon.replace(objects=()), "panda").objects == ()


def test_a_hand_gets_the_objects_in_its_floating_frame_only():
    canon = rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=0))[0]
    floating = rwsdk.retarget(canon, "allegro-right")
    assert [o.name for o in floating.objects] == [o.name for o in canon.objects]  # palm poses in the demo's frame
    fixed = rwsdk.retarget(canon, "allegro-right", wrist="fixed")  # palm in the human wrist frame: no canonical poses
    assert fixed.objects == ()
