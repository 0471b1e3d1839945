"""LeRobot 0.6.1 itself loads the exports: ``LeRobotDataset(repo_id, root=...)`` and its own decoders, in the isolated
environment of :mod:`rwsdk_export.lerobot_env` (built on first use and cached: about 2 GB from PyPI, 5.7 GB on disk).

Every item of every episode is read (every video frame decoded within LeRobot's 1e-4 s tolerance), for AV1 and h264;
``item["task"]`` is the sentence; features, shapes, fps, episode boundaries and stats are LeRobot's reading of what
was written; the decoded images are the rendered frames of the same index.
"""

from __future__ import annotations

import json
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

import rwsdk

pq = pytest.importorskip("pyarrow.parquet")


@pytest.fixture(scope="module")
def lerobot_env():
    from rwsdk_export.lerobot_env import ensure_environment

    return ensure_environment()


@pytest.fixture(scope="module")
def episodes():
    """Rendered with MuJoCo's default 4096 shadow map, as when the B-frame failure was measured: whether libx264's
    B-frames break the joins depends on the images, and with the image-sized maps (rwsdk_mujoco.shadow_size) these
    clips happen to decode fine, so test_h264_b_frames_break_lerobots_tolerance would stop proving the check live."""
    import rwsdk_mujoco.render
    from lerobot_testdata import replayed_episodes

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(rwsdk_mujoco.render, "shadow_size", lambda width, height: rwsdk_mujoco.render.SHADOW_MAX)
        return list(replayed_episodes.__wrapped__())  # not the cached renders of test_lerobot_columns


def _export_and_load(episodes, root, codec, env, stride=1):
    from rwsdk_export.lerobot_env import load_with_lerobot

    out = rwsdk.get_plugin("exporter", "lerobot").export(episodes, root, video_codec=codec)
    return out, load_with_lerobot(out, env=env, stride=stride)


@pytest.mark.parametrize("codec", ["av1", "h264"])
def test_lerobot_loads_every_frame(codec, episodes, lerobot_env, tmp_path):
    out, got = _export_and_load(episodes, tmp_path / "ds", codec, lerobot_env)
    rep, items = got.report, got.items
    info = json.loads((out / "meta/info.json").read_text())
    n = sum(ep.num_frames for ep in episodes)
    assert rep["lerobot"] == "0.6.1" and rep["tolerance_s"] == 1e-4
    assert rep["errors"] == [] and rep["len"] == n == len(items["_index"])  # every frame of every episode decoded
    assert not [w for w in rep["warnings"] if "Unknown fields" in w]
    assert rep["fps"] == 30 and rep["fps_type"] == "int"
    assert (rep["total_episodes"], rep["total_frames"], rep["num_episodes"]) == (len(episodes), n, len(episodes))
    sentence = episodes[0].task
    assert sentence and rep["tasks"] == [sentence] and rep["task_index_of"] == {sentence: 0}
    assert set(items["task"].tolist()) == {sentence}  # item["task"] is the sentence, not its index
    assert rep["features"] == {k: {"dtype": f["dtype"], "shape": f["shape"]} for k, f in info["features"].items()}
    assert rep["camera_keys"] == ["observation.images.third_person", "observation.images.wrist"]
    lengths = [ep.num_frames for ep in episodes]
    assert rep["episodes"]["length"] == lengths
    assert rep["episodes"]["dataset_from_index"] == np.cumsum([0, *lengths[:-1]]).tolist()
    assert rep["episodes"]["dataset_to_index"] == np.cumsum(lengths).tolist()
    stats = json.loads((out / "meta/stats.json").read_text())
    for feat in ("observation.state", "action", "observation.ee_pose", "observation.images.wrist"):
        for k in ("min", "max", "mean", "std", "count"):
            np.testing.assert_allclose(
                np.ravel(rep["stats"][feat][k]), np.ravel(stats[feat][k]), rtol=1e-6, err_msg=f"{feat} {k}"
            )
    data = pq.read_table(out / "data/chunk-000/file-000.parquet")
    for feat in ("observation.state", "action", "observation.environment_state", "observation.human.left_hand.keypoints"):
        want = np.array(data.column(feat).to_pylist(), dtype=np.float32)
        np.testing.assert_array_equal(items[feat], want, err_msg=feat)  # the rows LeRobot returns are the rows written
    assert items["episode_index"].tolist() == data.column("episode_index").to_pylist()
    np.testing.assert_allclose(items["timestamp"], data.column("timestamp").to_numpy(), atol=0)
    assert items["observation.images.wrist"].shape == (n, 48, 64, 3)
    for cam in ("third_person", "wrist"):
        src = np.concatenate([ep.frames[cam] for ep in episodes]).astype(float)
        dec = items[f"observation.images.{cam}"].astype(float)
        same = np.abs(dec - src).mean()
        assert same < 4.0, (cam, same)  # lossy codecs (measured 1.4-2.2 grey levels), the same images
        # the decoded frames are those of their own index, not a neighbour's (measured 1.9-3.1 against a neighbour)
        prev, nxt = np.abs(dec[1:] - src[:-1]).mean(), np.abs(dec[:-1] - src[1:]).mean()
        assert same < min(prev, nxt), (cam, same, prev, nxt)


def test_h264_b_frames_break_lerobots_tolerance(episodes, lerobot_env, tmp_path, monkeypatch):
    """The check can fail: with libx264's default B-frames, frames after the second join decode 0.3 ms early."""
    from rwsdk_export import lerobot_video

    monkeypatch.setitem(lerobot_video.CODECS, "h264", ("libx264", ("-crf", "10")))
    _, got = _export_and_load(episodes, tmp_path / "ds", "h264", lerobot_env, stride=7)  # every 7th frame is enough
    errors = got.report["errors"]
    assert len(errors) > 10 and all("FrameTimestampError" in e["error"] for e in errors)
    assert min(e["index"] for e in errors) >= episodes[0].num_frames  # the first clip is fine; after a join it is not


def test_the_environment_keeps_its_folder_and_refuses_another_python(lerobot_env, tmp_path):
    import sys

    from rwsdk_export.lerobot_env import ensure_environment, env_key

    from rwsdk.errors import IsolatedEnvironmentError

    # the folder built before rwsdk.plugins.isolated_env existed is the one found (no rebuild)
    assert env_key("cp312", "linux-x86_64") == "9c8362547ded"
    assert lerobot_env.path.name == f"lerobot-0.6.1-{env_key(lerobot_env.record['python'], lerobot_env.record['platform'])}"
    if sys.version_info[:2] != (3, 12):
        with pytest.raises(IsolatedEnvironmentError, match=r"needs CPython 3\.12") as info:
            ensure_environment(cache_dir=tmp_path, base_python=sys.executable)
        assert info.value.step == "probe the base interpreter" and list(tmp_path.iterdir()) == []


def test_lerobot_loads_the_trajectory_objects(episodes, lerobot_env, tmp_path):
    """Trajectories carrying objects of their own (the box 0.1 m further in x than the demo's, as a robot carrying it
    elsewhere would): LeRobot's rows of observation.environment_state are those poses, named and sourced in info."""
    import dataclasses

    from rwsdk_export import Episode

    moved = []
    for ep in episodes:
        box = ep.trajectory.objects[0]  # rwsdk.retarget gave the arm the demo's box on its frames
        poses = box.poses.copy()
        poses[:, 0, 3] += 0.1
        traj = dataclasses.replace(ep.trajectory, objects=(dataclasses.replace(box, poses=poses),))
        moved.append(Episode(ep.episode_id, ep.demo, traj, ep.report, ep.frames, replay_state=ep.replay_state))
    out, got = _export_and_load(moved, tmp_path / "ds", "h264", lerobot_env, stride=3)
    assert got.report["errors"] == []
    feat = json.loads((out / "meta/info.json").read_text())["features"]["observation.environment_state"]
    assert feat["names"][:3] == ["box.x", "box.y", "box.z"] and feat["info"]["objects"] == ["box"]
    assert feat["info"]["source"].startswith("the trajectory's objects") and feat["info"]["frame"].startswith("canonical")
    want = np.concatenate([ep.trajectory.objects[0].poses[:, :3, 3] for ep in moved])[got.items["_index"]]
    env = got.items["observation.environment_state"]
    np.testing.assert_allclose(env[:, :3], want, atol=1e-6)
    demo = np.concatenate([ep.demo.objects[0].poses[:, :3, 3] for ep in moved])[got.items["_index"]]
    assert np.abs(env[:, 0] - demo[:, 0]).min() > 0.09  # the trajectory's box, not the demo's
