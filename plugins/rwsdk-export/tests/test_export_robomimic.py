"""robomimic 0.3.0 loads rwsdk's HDF5 exports with its own ``SequenceDataset`` and batches them with torch's
DataLoader: its defaults (next_obs loaded, no frame stack), a frame stack with action sequences (as its diffusion
and transformer policies use), one file per embodiment (what ``rwsdk run`` writes) and a mixed file through
``mask/<embodiment>``; ``env_args`` answers robomimic's ``EnvUtils.get_env_type``. Every sample is compared with
the trajectory it came from. robomimic runs in its own cached environment (tests/robomimic_env.py: built once,
about 30 s, 1.1 GB)."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

import rwsdk

h5py = pytest.importorskip("h5py")
HERE = Path(__file__).parent


@pytest.fixture(scope="module")
def robomimic_python() -> Path:
    import robomimic_env

    return robomimic_env.ensure()


@pytest.fixture(scope="module")
def episodes():
    from mixed_episodes import mixed_episodes

    return mixed_episodes()


def load(python: Path, path: Path, out: Path, **kwargs) -> dict[str, np.ndarray]:
    proc = subprocess.run(
        [str(python), str(HERE / "robomimic_load.py"), str(path), str(out), json.dumps(kwargs)],
        capture_output=True,
        text=True,
        timeout=300,
        stdin=subprocess.DEVNULL,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    with np.load(out, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def check_samples(got: dict[str, np.ndarray], demos: dict[str, object], stack: int, seq: int) -> None:
    """Every sample i of demo d at frame t: obs frames t - stack + 1 .. t + seq - 1 and actions over the same
    window (robomimic pads by repeating the first / last frame), next_obs one frame later, from the source."""
    length = stack - 1 + seq
    assert len(got["demo"]) == sum(ep.num_frames for ep in demos.values())
    assert sorted(set(got["demo"].tolist())) == sorted(demos)
    for i, (d, t) in enumerate(zip(got["demo"].tolist(), got["index_in_demo"].tolist())):
        ep = demos[d]
        tr, n = ep.trajectory, ep.num_frames
        win = np.clip(np.arange(t - stack + 1, t + seq), 0, n - 1)
        nxt = np.minimum(win + 1, n - 1)
        action = np.concatenate([tr.q[nxt], tr.gripper[win, None]], axis=1)
        np.testing.assert_allclose(got["actions"][i].reshape(length, -1), action, atol=1e-6, err_msg=f"{d}[{t}]")
        np.testing.assert_allclose(got["obs/joint_pos"][i].reshape(length, -1), tr.q[win], atol=1e-6)
        np.testing.assert_allclose(got["next_obs/joint_pos"][i].reshape(length, -1), tr.q[nxt], atol=1e-6)
        np.testing.assert_allclose(got["obs/gripper"][i].reshape(length), tr.gripper[win], atol=1e-6)
        np.testing.assert_allclose(got["obs/eef_pos"][i].reshape(length, 3), tr.ee_poses[win, :3, 3], atol=1e-6)
        np.testing.assert_allclose(got["dones"][i].reshape(length), (win == n - 1).astype(float))
        if "obs/third_person_image" in got:  # the dataset hands out the stored uint8 HWC frames
            img = got["obs/third_person_image"][i].reshape(length, 48, 64, 3)
            np.testing.assert_array_equal(img, ep.frames["third_person"][win])


def test_one_file_per_embodiment_with_robomimic_defaults(robomimic_python, episodes, tmp_path):
    exp = rwsdk.get_plugin("exporter", "hdf5")
    for emb in ("panda", "ur5e"):
        mine = [ep for ep in episodes if ep.trajectory.embodiment == emb]
        path = exp.export(mine, tmp_path / f"{emb}.hdf5")
        demos = {f"demo_{i}": ep for i, ep in enumerate(mine)}
        got = load(robomimic_python, path, tmp_path / f"{emb}.npz")  # every SequenceDataset default
        assert int(got["env_type"]) == int(got["gym_type"]) and not bool(got["is_robosuite"])
        assert int(got["n_demos"]) == len(mine)
        check_samples(got, demos, stack=1, seq=1)
        got = load(robomimic_python, path, tmp_path / f"{emb}s.npz", frame_stack=2, seq_length=8, hdf5_cache_mode="all")
        check_samples(got, demos, stack=2, seq=8)


def test_mixed_file_through_embodiment_masks(robomimic_python, episodes, tmp_path):
    path = rwsdk.get_plugin("exporter", "hdf5").export(episodes, tmp_path / "mixed.hdf5")
    with h5py.File(path, "a") as f:  # only low-dimensional keys: the ur5e demo has no camera
        for i in range(len(episodes)):
            for group in ("obs", "next_obs"):
                if f"data/demo_{i}/{group}/third_person_image" in f:
                    del f[f"data/demo_{i}/{group}/third_person_image"]
    for emb in ("panda", "ur5e"):
        demos = {f"demo_{i}": ep for i, ep in enumerate(episodes) if ep.trajectory.embodiment == emb}
        got = load(robomimic_python, path, tmp_path / f"m{emb}.npz", filter_by_attribute=emb, frame_stack=3)
        assert got["actions"].shape[-1] == (10 if emb == "panda" else 8)
        check_samples(got, demos, stack=3, seq=1)


def test_rwsdk_run_export_of_a_real_capture(robomimic_python, tmp_path):
    """`rwsdk run` on the HOT3D capture folder of tests/data (real hands and objects, Apache-2.0): robomimic's
    defaults load export/hdf5/panda.hdf5 and every sample matches the unit's saved trajectory."""
    import shutil

    from rwsdk_export.pipeline import load_config, run_pipeline
    from rwsdk_export.pipeline.runner import load_episodes

    shutil.copytree(HERE.parents[2] / "tests/data/hot3d", tmp_path / "demos")
    (tmp_path / "p.toml").write_text(
        '[input]\nfolder = "demos"\npattern = "P0003_*"\n[retarget]\nembodiments = ["panda"]\n'
        '[replay]\nkeep_failed = true\n[export]\nformats = ["hdf5"]\nout = "out"\n'
    )
    cfg = load_config(tmp_path / "p.toml")
    assert run_pipeline(cfg, progress=False)["done"] == 1
    eps = load_episodes(cfg)
    got = load(robomimic_python, tmp_path / "out/export/hdf5/panda.hdf5", tmp_path / "hot3d.npz")
    check_samples(got, {f"demo_{i}": ep for i, ep in enumerate(eps)}, stack=1, seq=1)


def _with_moved_objects(ep):
    """``ep`` whose trajectory carries its own objects, unlike the demo's: the box 0.1 m further in x (as a robot that
    carries it elsewhere would) and a second object, a lid 5 cm above it with invalid frames."""
    import dataclasses

    from rwsdk_export import Episode

    box = ep.demo.objects[0]
    moved = box.poses.copy()
    moved[:, 0, 3] += 0.1
    lid_poses = moved.copy()
    lid_poses[:, 2, 3] += 0.05
    valid = np.ones(len(moved), bool)
    valid[::5] = False
    lid_poses[~valid] = np.nan
    tracks = (
        dataclasses.replace(box, poses=moved),
        rwsdk.ObjectTrack("lid", box.timestamps, lid_poses, valid=valid),
    )
    traj = dataclasses.replace(ep.trajectory, objects=tracks)
    return Episode(ep.episode_id, ep.demo, traj, ep.report, ep.frames)


def test_trajectory_objects_load_in_robomimic(robomimic_python, episodes, tmp_path):
    """A trajectory with objects of its own: robomimic's SequenceDataset hands out obs/object = every trajectory
    object's pose (not the demo's), concatenated in the demo's object_names order, with obs/object_valid."""
    ep = _with_moved_objects(next(e for e in episodes if e.trajectory.embodiment == "ur5e"))
    assert ep.objects_source == "trajectory"
    path = rwsdk.get_plugin("exporter", "hdf5").export([ep], tmp_path / "obj.hdf5")
    with h5py.File(path) as f:
        assert json.loads(f["data/demo_0"].attrs["object_names"]) == ["box", "lid"]
        assert f["data/demo_0"].attrs["objects_source"] == "trajectory"
    got = load(robomimic_python, path, tmp_path / "obj.npz", frame_stack=2)
    check_samples(got, {"demo_0": ep}, stack=2, seq=1)
    n = ep.num_frames
    obj = got["obs/object"].reshape(n, 2, 14)[:, -1].reshape(n, 2, 7)  # the stack's current frame
    valid = got["obs/object_valid"].reshape(n, 2, 2)[:, -1]
    box, lid = ep.trajectory.objects
    np.testing.assert_allclose(obj[:, 0, :3], box.poses[:, :3, 3], atol=1e-6)
    assert not np.allclose(obj[:, 0, :3], ep.demo.objects[0].poses[:, :3, 3], atol=0.05)  # not the demo's box
    np.testing.assert_allclose(obj[lid.valid, 1, :3], lid.poses[lid.valid, :3, 3], atol=1e-6)
    assert np.isnan(obj[~lid.valid, 1]).all() and valid[:, 1].tolist() == lid.valid.tolist() and valid[:, 0].all()
    np.testing.assert_allclose(np.linalg.norm(obj[:, 0, 3:], axis=1), 1.0, atol=1e-6)  # (w, x, y, z) unit quaternions
