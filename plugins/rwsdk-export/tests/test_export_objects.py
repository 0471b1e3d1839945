"""Every exporter writes the trajectory's objects (RobotTrajectory.objects) when it carries them, else the demo's."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from rwsdk_export import Episode

import rwsdk

h5py = pytest.importorskip("h5py")


@pytest.fixture(scope="module")
def episodes():
    """Panda on a generated pick-and-place: as retargeted (the demo's box on its frames), with the box moved 0.1 m
    and a lid of its own, and with no trajectory objects (the demo's box is exported)."""
    demo = rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=3))[0]
    traj = rwsdk.retarget(demo, "panda")
    box = traj.objects[0]
    poses = box.poses.copy()
    poses[:, 0, 3] += 0.1
    lid_valid = np.arange(traj.num_frames) % 4 != 0
    lid = rwsdk.ObjectTrack("lid", traj.timestamps, np.where(lid_valid[:, None, None], poses, np.nan), valid=lid_valid)
    moved = dataclasses.replace(traj, objects=(dataclasses.replace(box, poses=poses), lid))
    return (
        Episode("as_retargeted", demo, traj),
        Episode("moved", demo, moved),
        Episode("demo_only", demo, dataclasses.replace(traj, objects=())),
    )


def test_episode_objects_and_their_source(episodes):
    plain, moved, demo_only = episodes
    assert [o.name for o in plain.objects] == ["box"] and plain.objects_source == "trajectory"
    assert [o.name for o in moved.objects] == ["box", "lid"]
    assert demo_only.objects_source == "demo" and demo_only.objects[0] is demo_only.aligned_demo.objects[0]


def test_npz_writes_every_object_pose(episodes, tmp_path):
    out = rwsdk.get_plugin("exporter", "npz").export(list(episodes), tmp_path / "npz")
    with np.load(out / "moved.npz") as z:
        assert z["object_names"].tolist() == ["box", "lid"] and str(z["objects_source"]) == "trajectory"
        ep = episodes[1]
        box, lid = ep.trajectory.objects
        np.testing.assert_array_equal(z["objects_pose"][:, 0, :3], box.poses[:, :3, 3])
        np.testing.assert_array_equal(z["object_pos"], box.poses[:, :3, 3])  # the first object, as before
        assert z["objects_valid"][:, 1].tolist() == lid.valid.tolist() and np.isnan(z["objects_pose"][~lid.valid, 1]).all()
        q = z["objects_pose"][:, 0, 3:]
        np.testing.assert_allclose(rwsdk.conventions.quat_wxyz_to_matrix(q), box.poses[:, :3, :3], atol=1e-12)
    with np.load(out / "demo_only.npz") as z:
        assert str(z["objects_source"]) == "demo"
        np.testing.assert_array_equal(z["object_pos"], episodes[2].demo.objects[0].poses[:, :3, 3])


def test_hdf5_obs_object_concatenates_every_object(episodes, tmp_path):
    path = rwsdk.get_plugin("exporter", "hdf5").export(list(episodes), tmp_path / "o.hdf5")
    with h5py.File(path) as f:
        g = f["data/demo_1"]
        assert json.loads(g.attrs["object_names"]) == ["box", "lid"] and g.attrs["objects_source"] == "trajectory"
        obj, valid = g["obs/object"][()], g["obs/object_valid"][()]
        box, lid = episodes[1].trajectory.objects
        assert obj.shape == (episodes[1].num_frames, 14) and valid.shape == (episodes[1].num_frames, 2)
        np.testing.assert_array_equal(obj[:, :3], box.poses[:, :3, 3])
        np.testing.assert_array_equal(obj[lid.valid, 7:10], lid.poses[lid.valid, :3, 3])
        np.testing.assert_array_equal(g["next_obs/object"][()][:-1], obj[1:])  # next_obs over it as for every key
        assert f["data/demo_2"]["obs/object"].shape[1] == 7
        units = json.loads(f["data"].attrs["env_args"])["units"]
        assert "objects_pose" in units and "quaternion" in units["objects_pose"]
