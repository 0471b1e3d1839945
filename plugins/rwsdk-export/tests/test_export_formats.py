"""npz / HDF5 / LeRobot v3 exporters: real retargeted + replayed episodes, read back with numpy, h5py, pyarrow."""

from __future__ import annotations

import json
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest
from rwsdk_export import Episode

import rwsdk
from rwsdk.errors import ValidationError

h5py = pytest.importorskip("h5py")
pq = pytest.importorskip("pyarrow.parquet")


@pytest.fixture(scope="module")
def episodes():
    from rwsdk_export_testdata import rendered_episodes

    return list(rendered_episodes())


def test_npz_roundtrip(episodes, tmp_path):
    out = rwsdk.get_plugin("exporter", "npz").export(episodes, tmp_path / "npz")
    index = json.loads((out / "index.json").read_text())
    assert [e["episode_id"] for e in index["episodes"]] == ["seed0__panda", "seed1__panda"]
    for ep in episodes:
        with np.load(out / f"{ep.episode_id}.npz", allow_pickle=False) as z:
            np.testing.assert_array_equal(z["q"], ep.trajectory.q)
            np.testing.assert_array_equal(z["action"][:-1, :-1], ep.trajectory.q[1:])
            assert list(z["joint_names"]) == list(ep.trajectory.joint_names)
            assert list(z["joint_units"]) == ["rad"] * 7 + ["m"] * 2
            assert bool(z["success"]) == ep.report["success"]
            np.testing.assert_allclose(z["ee_pos"], ep.trajectory.ee_poses[:, :3, 3])


def test_npz_refuses_existing_and_duplicates(episodes, tmp_path):
    exp = rwsdk.get_plugin("exporter", "npz")
    exp.export(episodes, tmp_path / "a")
    with pytest.raises(ValidationError, match="does not exist"):
        exp.export(episodes, tmp_path / "a")
    with pytest.raises(ValidationError, match="unique episode ids"):
        exp.export([episodes[0], episodes[0]], tmp_path / "b")
    with pytest.raises(ValidationError, match="Episode"):
        exp.export([episodes[0].trajectory], tmp_path / "c")


def test_hdf5_robomimic_layout(episodes, tmp_path):
    path = rwsdk.get_plugin("exporter", "hdf5").export(episodes, tmp_path / "d.hdf5")
    with h5py.File(path, "r") as f:
        assert f["data"].attrs["total"] == sum(ep.num_frames for ep in episodes)
        env = json.loads(f["data"].attrs["env_args"])
        assert env["embodiments"]["panda"]["joint_units"][-1] == "m"
        assert [n.decode() for n in f["mask/train"][()]] == ["demo_0", "demo_1"]
        for i, ep in enumerate(episodes):
            g = f[f"data/demo_{i}"]
            assert g.attrs["num_samples"] == ep.num_frames and g.attrs["episode_id"] == ep.episode_id
            np.testing.assert_array_equal(g["obs/joint_pos"][()], ep.trajectory.q)
            assert g["actions"].shape == (ep.num_frames, 10)
            assert g["rewards"][-1] == (1.0 if ep.success else 0.0) and g["dones"][()].sum() == 1
            q = g["obs/eef_quat"][()]
            np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-9)
            assert g["obs/third_person_image"].shape == (ep.num_frames, 48, 64, 3)


def test_lerobot_v3_schema(episodes, tmp_path):
    import imageio_ffmpeg

    out = rwsdk.get_plugin("exporter", "lerobot").export(episodes, tmp_path / "ds")
    info = json.loads((out / "meta/info.json").read_text())
    for key in (
        "codebase_version",
        "robot_type",
        "total_episodes",
        "total_frames",
        "total_tasks",
        "chunks_size",
        "fps",
        "splits",
        "data_path",
        "video_path",
        "features",
    ):
        assert key in info, key
    assert info["codebase_version"] == "v3.0" and info["total_episodes"] == 2
    n = sum(ep.num_frames for ep in episodes)
    assert info["total_frames"] == n and info["splits"] == {"train": "0:2"}
    feats = info["features"]
    assert feats["observation.state"]["names"] == list(episodes[0].trajectory.joint_names)
    assert feats["observation.images.third_person"]["dtype"] == "video"
    assert "rwsdk" not in info  # LeRobot drops fields it does not know: rwsdk's own record is meta/rwsdk.json
    assert json.loads((out / "meta/rwsdk.json").read_text())["joint_units"] == ["rad"] * 7 + ["m"] * 2
    assert feats["observation.state"]["info"]["unit_per_name"] == ["rad"] * 7 + ["m"] * 2
    data = pq.read_table(out / info["data_path"].format(chunk_index=0, file_index=0))
    assert data.num_rows == n
    for name, f in feats.items():
        if f["dtype"] != "video":
            assert name in data.column_names, name
    assert data.column("index").to_pylist() == list(range(n))
    state = np.array(data.column("observation.state").to_pylist())
    assert state.shape == (n, 9)
    np.testing.assert_allclose(state[: episodes[0].num_frames], episodes[0].trajectory.q, atol=1e-6)
    eps = pq.read_table(out / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    assert [e["length"] for e in eps] == [ep.num_frames for ep in episodes]
    assert eps[1]["dataset_from_index"] == eps[0]["dataset_to_index"] == episodes[0].num_frames
    assert eps[0]["stats/observation.state/count"] == [episodes[0].num_frames]
    tasks = pq.read_table(out / "meta/tasks.parquet")
    assert tasks.to_pylist() == [{"task_index": 0, "task": episodes[0].task}]
    assert json.loads(tasks.schema.metadata[b"pandas"])["index_columns"] == ["task"]  # the sentence is the index
    stats = json.loads((out / "meta/stats.json").read_text())
    np.testing.assert_allclose(stats["observation.state"]["mean"], state.mean(0), atol=1e-5)
    np.testing.assert_allclose(stats["observation.state"]["std"], state.std(0), atol=1e-5)
    video = out / info["video_path"].format(video_key="observation.images.third_person", chunk_index=0, file_index=0)
    gen = imageio_ffmpeg.read_frames(str(video))
    meta = next(gen)
    w, h = meta["size"]
    frames = np.stack([np.frombuffer(b, np.uint8).reshape(h, w, 3) for b in gen])
    assert frames.shape == (n, 48, 64, 3)
    assert eps[1]["videos/observation.images.third_person/from_timestamp"] == pytest.approx(episodes[0].num_frames / info["fps"])
    src = np.concatenate([ep.frames["third_person"] for ep in episodes])
    assert np.abs(frames.astype(float) - src).mean() < 12.0  # lossy AV1 (the default codec), same images


def test_lerobot_refuses_mixed_embodiments(episodes, tmp_path):
    demo = episodes[0].demo
    other = Episode("ur5e", demo, rwsdk.retarget(demo, "ur5e"))
    from rwsdk_export.episode import joint_units

    assert joint_units(other) == ["rad"] * 7  # the Robotiq finger_joint is a hinge of the gripper MJCF
    with pytest.raises(ValidationError, match="one embodiment per dataset"):
        rwsdk.get_plugin("exporter", "lerobot").export([episodes[0], other], tmp_path / "x")


@pytest.mark.parametrize("umask", [0o022, 0o077])
def test_every_exported_file_and_folder_takes_the_umask(episodes, tmp_path, umask):
    """Exports are staged in private temporary folders and renamed into place; what lands must have the modes
    the user's umask gives (issue 22: files were 0600 and folders 0700 whatever the umask)."""
    import stat

    old = os.umask(umask)
    try:
        outs = [rwsdk.get_plugin("exporter", "npz").export(episodes, tmp_path / "npz"),
                rwsdk.get_plugin("exporter", "hdf5").export(episodes, tmp_path / "d.hdf5"),
                rwsdk.get_plugin("exporter", "lerobot").export(episodes, tmp_path / "ds")]  # fmt: skip
    finally:
        os.umask(old)
    paths = [p for out in outs for p in ([out, *out.rglob("*")] if out.is_dir() else [out])]
    assert len(paths) > 10  # npz episodes + index, the HDF5 file, LeRobot's meta / data / videos
    for p in paths:
        want = (0o777 if p.is_dir() else 0o666) & ~umask
        assert stat.S_IMODE(p.stat().st_mode) == want, (p, oct(stat.S_IMODE(p.stat().st_mode)))
