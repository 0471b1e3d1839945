"""npz and HDF5 exports read back with numpy and h5py and compared, episode by episode and frame by frame, with the
trajectories and demos they came from: actions (joint targets and the gripper column), state, EE pose (quaternion
order checked against rwsdk's matrix -> quaternion and, independently, against scipy's), object poses, timestamps,
rewards and dones, next_obs. Two embodiments (panda 10-D actions, ur5e 8-D) in one export."""

from __future__ import annotations

import json
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import rwsdk
from rwsdk.conventions import matrix_to_quat_wxyz

h5py = pytest.importorskip("h5py")


@pytest.fixture(scope="module")
def episodes():
    from mixed_episodes import mixed_episodes

    eps = mixed_episodes()
    for ep in eps:  # the checks below can only catch a zeroed gripper on an episode whose gripper closes
        assert ep.trajectory.gripper.max() > 0.5 and ep.trajectory.gripper.min() < 0.5, ep.episode_id
        assert ep.report["success"], ep.episode_id
    return eps


def check_quat_wxyz(quat: np.ndarray, poses: np.ndarray, what: str) -> None:
    """(T, 4) ``quat`` is (w, x, y, z) of the rotations of (T, 4, 4) ``poses``: equal to rwsdk's
    ``matrix_to_quat_wxyz`` up to sign, and scipy (x, y, z, w) of the reordered columns gives back the matrices."""
    ref = np.array([matrix_to_quat_wxyz(p[:3, :3]) for p in poses])
    np.testing.assert_allclose(np.abs(np.sum(quat * ref, axis=1)), 1.0, atol=1e-9, err_msg=what)
    mats = Rotation.from_quat(quat[:, [1, 2, 3, 0]]).as_matrix()
    np.testing.assert_allclose(mats, poses[:, :3, :3], atol=1e-9, err_msg=what)


def expected(ep) -> dict[str, np.ndarray]:
    """Per-frame values straight from the trajectory and the demo (not through rwsdk_export.episode_arrays)."""
    tr = ep.trajectory
    t = np.arange(tr.num_frames)
    nxt = np.minimum(t + 1, tr.num_frames - 1)
    obj = ep.aligned_demo.objects[0].poses
    return {
        "q": tr.q,
        "action": np.concatenate([tr.q[nxt], tr.gripper[:, None]], axis=1),
        "gripper": tr.gripper,
        "ee_pos": tr.ee_poses[:, :3, 3],
        "ee_poses": tr.ee_poses,
        "object_pos": obj[:, :3, 3],
        "object_poses": obj,
        "timestamps": tr.timestamps,
        "source_time": ep.demo.timestamps,
        "next": nxt,
    }


def test_npz_every_episode_matches_its_source(episodes, tmp_path):
    out = rwsdk.get_plugin("exporter", "npz").export(episodes, tmp_path / "npz")
    index = json.loads((out / "index.json").read_text())
    assert [e["episode_id"] for e in index["episodes"]] == [ep.episode_id for ep in episodes]
    for ep in episodes:
        x = expected(ep)
        with np.load(out / f"{ep.episode_id}.npz", allow_pickle=False) as z:
            np.testing.assert_array_equal(z["q"], x["q"])
            np.testing.assert_array_equal(z["action"], x["action"])  # joint targets and the gripper column
            np.testing.assert_array_equal(z["gripper"], x["gripper"])
            np.testing.assert_allclose(z["ee_pos"], x["ee_pos"], atol=1e-12)
            check_quat_wxyz(z["ee_quat"], x["ee_poses"], f"{ep.episode_id} ee_quat")
            np.testing.assert_allclose(z["object_pos"], x["object_pos"], atol=1e-12)
            check_quat_wxyz(z["object_quat"], x["object_poses"], f"{ep.episode_id} object_quat")
            np.testing.assert_array_equal(z["timestamps"], x["timestamps"])
            np.testing.assert_array_equal(z["source_time"], x["source_time"])
            assert str(z["embodiment"]) == ep.trajectory.embodiment and bool(z["success"]) is True


def test_hdf5_every_demo_matches_its_source(episodes, tmp_path):
    path = rwsdk.get_plugin("exporter", "hdf5").export(episodes, tmp_path / "all.hdf5")
    with h5py.File(path, "r") as f:
        env = json.loads(f["data"].attrs["env_args"])
        assert env["type"] == 2 and env["env_kwargs"] == {} and env["env_name"] == "rwsdk/panda+rwsdk/ur5e"
        assert [n.decode() for n in f["mask/panda"][()]] == ["demo_0", "demo_1"]
        assert [n.decode() for n in f["mask/ur5e"][()]] == ["demo_2"]
        assert f["data"].attrs["total"] == sum(ep.num_frames for ep in episodes)
        for i, ep in enumerate(episodes):
            g, x = f[f"data/demo_{i}"], expected(ep)
            assert g.attrs["episode_id"] == ep.episode_id and g.attrs["num_samples"] == ep.num_frames
            np.testing.assert_array_equal(g["actions"][()], x["action"])
            np.testing.assert_array_equal(g["states"][()], x["q"])
            np.testing.assert_array_equal(g["obs/joint_pos"][()], x["q"])
            np.testing.assert_array_equal(g["obs/gripper"][()][:, 0], x["gripper"])
            np.testing.assert_allclose(g["obs/eef_pos"][()], x["ee_pos"], atol=1e-12)
            check_quat_wxyz(g["obs/eef_quat"][()], x["ee_poses"], f"demo_{i} eef_quat")
            obj = g["obs/object"][()]
            np.testing.assert_allclose(obj[:, :3], x["object_pos"], atol=1e-12)
            check_quat_wxyz(obj[:, 3:], x["object_poses"], f"demo_{i} object quaternion")
            np.testing.assert_array_equal(g["obs/timestamps"][()], x["timestamps"])
            np.testing.assert_array_equal(g["obs/source_time"][()], x["source_time"])
            rewards, dones = g["rewards"][()], g["dones"][()]
            assert rewards.tolist() == [0.0] * (ep.num_frames - 1) + [1.0]
            assert dones.tolist() == [0] * (ep.num_frames - 1) + [1]
            assert sorted(g["next_obs"]) == sorted(g["obs"])
            for key in g["obs"]:
                np.testing.assert_array_equal(g[f"next_obs/{key}"][()], g[f"obs/{key}"][()][x["next"]], err_msg=key)
            if ep.frames:
                np.testing.assert_array_equal(g["obs/third_person_image"][()], ep.frames["third_person"])
