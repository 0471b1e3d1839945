"""LeRobot export read back with pyarrow: every episode's every column against the source trajectory, demo and replay."""

from __future__ import annotations

import json
import os
import warnings

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import rwsdk
from rwsdk.conventions import matrix_to_quat_wxyz

pq = pytest.importorskip("pyarrow.parquet")


@pytest.fixture(scope="module")
def episodes():
    from lerobot_testdata import replayed_episodes

    return list(replayed_episodes())


@pytest.fixture(scope="module")
def dataset(episodes, tmp_path_factory):
    out = rwsdk.get_plugin("exporter", "lerobot").export(episodes, tmp_path_factory.mktemp("lr") / "ds", video_codec="h264")
    info = json.loads((out / "meta/info.json").read_text())
    data = pq.read_table(out / "data/chunk-000/file-000.parquet").to_pydict()
    cols = {k: np.array(v, dtype=float) for k, v in data.items()}
    return out, info, cols


def _episode(cols, e):
    rows = cols["episode_index"] == e
    return {k: v[rows] for k, v in cols.items()}


def _same_quat(a, b):
    """(T, 4) quaternions equal up to sign, row by row."""
    sign = np.sign(np.sum(a * b, axis=1, keepdims=True))
    np.testing.assert_allclose(a * sign, b, atol=1e-5)


def test_info_has_only_lerobot_fields_and_an_int_fps(dataset):
    out, info, _ = dataset
    lerobot_fields = {
        "codebase_version",
        "fps",
        "features",
        "total_episodes",
        "total_frames",
        "total_tasks",
        "chunks_size",
        "data_files_size_in_mb",
        "video_files_size_in_mb",
        "data_path",
        "video_path",
        "robot_type",
        "splits",
        "tools",
    }
    assert set(info) <= lerobot_fields  # DatasetInfo's fields (LeRobot 0.6.1): anything else is dropped with a warning
    assert info["fps"] == 30 and isinstance(info["fps"], int)
    meta = json.loads((out / "meta/rwsdk.json").read_text())
    assert meta["state_source"] == "replay" and meta["quaternion_order"] == "wxyz" and meta["left_out"] == {}
    for name, f in info["features"].items():
        if f["dtype"] != "video" and name not in ("frame_index", "episode_index", "index", "task_index"):
            assert "unit" in f["info"], name  # units travel with each feature, where LeRobot keeps them


def test_action_state_velocity_every_episode(episodes, dataset):
    _, info, cols = dataset
    n = len(episodes[0].trajectory.joint_names)
    assert info["features"]["observation.state"]["info"]["source"].startswith("simulated replay")
    for e, ep in enumerate(episodes):
        c, tr = _episode(cols, e), ep.trajectory
        nxt = np.concatenate([tr.q[1:], tr.q[-1:]])
        np.testing.assert_allclose(c["action"][:, :n], nxt, atol=1e-5)  # the planned command
        np.testing.assert_allclose(c["action"][:, n], tr.gripper, atol=1e-6)
        assert tr.gripper.max() > 0.5 and tr.gripper.min() < 0.5  # the gripper column carries open and closed
        np.testing.assert_allclose(c["observation.state"], ep.replay_state["q"], atol=1e-5)  # the simulated q
        np.testing.assert_allclose(c["observation.velocity"], ep.replay_state["qd"], atol=1e-4)
        assert np.abs(c["observation.state"] - tr.q).max() > 1e-3  # simulated, not the planned q again
        dq = np.gradient(ep.replay_state["q"][:, :7], tr.timestamps, axis=0)  # arm joints: qd is dq/dt of the state
        assert np.median(np.abs(c["observation.velocity"][:, :7] - dq)) < 0.05 * np.abs(dq).max()


def test_ee_pose_base_pose_and_quaternion_order(episodes, dataset):
    _, _, cols = dataset
    for e, ep in enumerate(episodes):
        c, ee = _episode(cols, e), ep.trajectory.ee_poses
        np.testing.assert_allclose(c["observation.ee_pose"][:, :3], ee[:, :3, 3], atol=1e-6)
        quat = c["observation.ee_pose"][:, 3:]
        _same_quat(quat, np.array([matrix_to_quat_wxyz(m[:3, :3]) for m in ee]))
        # independently of rwsdk: scipy reads them scalar-first back into the same rotation matrices
        np.testing.assert_allclose(Rotation.from_quat(quat, scalar_first=True).as_matrix(), ee[:, :3, :3], atol=1e-5)
        base = np.asarray(ep.trajectory.metadata["base_pose"])
        np.testing.assert_allclose(c["observation.base_pose"][:, :3], np.repeat(base[None, :3, 3], ep.num_frames, 0), atol=1e-6)
        R = Rotation.from_quat(c["observation.base_pose"][:, 3:], scalar_first=True).as_matrix()
        np.testing.assert_allclose(R, np.repeat(base[None, :3, :3], ep.num_frames, 0), atol=1e-5)


def test_objects_and_both_hands(episodes, dataset):
    _, info, cols = dataset
    assert info["features"]["observation.environment_state"]["info"]["objects"] == ["box"]
    for e, ep in enumerate(episodes):
        c, demo = _episode(cols, e), ep.aligned_demo
        poses = demo.object("box").poses
        np.testing.assert_allclose(c["observation.environment_state"][:, :3], poses[:, :3, 3], atol=1e-6)
        R = Rotation.from_quat(c["observation.environment_state"][:, 3:7], scalar_first=True).as_matrix()
        np.testing.assert_allclose(R, poses[:, :3, :3], atol=1e-5)
        assert c["observation.environment_state.valid"].all()
        side = demo.hands[0].side
        other = {"left": "right", "right": "left"}[side]
        kp = c[f"observation.human.{side}_hand.keypoints"].reshape(-1, 21, 3)
        np.testing.assert_allclose(kp, demo.hand(side).keypoints, atol=1e-6)
        assert c[f"observation.human.{side}_hand.valid"].all()
        assert np.isnan(c[f"observation.human.{other}_hand.keypoints"]).all()  # this demo has no such hand
        assert not c[f"observation.human.{other}_hand.valid"].any()
    assert [ep.demo.hands[0].side for ep in episodes] == ["right", "right", "left"]


def test_cameras_success_done_and_timestamps(episodes, dataset):
    _, info, cols = dataset
    K = cols["observation.camera.wrist.intrinsics"][0].reshape(3, 3)
    assert K[0, 2] == 32 and K[1, 2] == 24 and K[0, 0] == K[1, 1] > 0  # 64 x 48, square pixels, centred
    for e, ep in enumerate(episodes):
        c = _episode(cols, e)
        third = c["observation.camera.third_person.extrinsics"]
        assert np.ptp(third, axis=0).max() < 1e-6  # a fixed camera
        wrist = c["observation.camera.wrist.extrinsics"]
        gap = np.linalg.norm(wrist[:, :3] - c["observation.ee_pose"][:, :3], axis=1)
        travel = np.linalg.norm(wrist[:, :3] - wrist[:1, :3], axis=1).max()
        assert travel > 0.05 and np.ptp(gap) < 0.01  # rides on the hand: moves with the TCP
        n = ep.num_frames
        assert c["next.done"].tolist() == [0.0] * (n - 1) + [1.0]
        assert c["next.success"][-1] == float(ep.success) and c["next.reward"][-1] == float(ep.success)
        assert c["next.reward"][:-1].sum() == 0
        np.testing.assert_allclose(c["timestamp"], np.arange(n) / info["fps"], atol=1e-6)
        t = ep.trajectory.timestamps
        np.testing.assert_allclose(c["timestamp"], t - t[0], atol=1e-5)  # the trajectory's own clock
        np.testing.assert_allclose(c["source_timestamp"], ep.source_time - ep.demo.timestamps[0], atol=1e-5)
        assert c["frame_index"].tolist() == list(range(n))


def test_episode_boundaries_and_stats(episodes, dataset):
    out, info, cols = dataset
    eps = pq.read_table(out / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    start = 0
    for e, (row, ep) in enumerate(zip(eps, episodes)):
        assert (row["dataset_from_index"], row["dataset_to_index"], row["length"]) == (
            start,
            start + ep.num_frames,
            ep.num_frames,
        )
        assert row["rwsdk/episode_id"] == ep.episode_id and row["rwsdk/success"] == ep.success
        c = _episode(cols, e)
        for feat in ("observation.state", "action", "observation.environment_state"):
            np.testing.assert_allclose(row[f"stats/{feat}/mean"], c[feat].mean(0), atol=1e-5)
            np.testing.assert_allclose(row[f"stats/{feat}/max"], c[feat].max(0), atol=1e-6)
        start += ep.num_frames
    assert cols["index"].tolist() == list(range(start)) and info["total_frames"] == start
    stats = json.loads((out / "meta/stats.json").read_text())
    for feat, f in info["features"].items():
        if f["dtype"] == "video":
            continue
        x = cols[feat].reshape(start, -1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # an all-NaN column's stats are NaN, as written
            want = {"min": np.nanmin(x, 0), "max": np.nanmax(x, 0), "mean": np.nanmean(x, 0), "std": np.nanstd(x, 0)}
        for k, v in want.items():
            np.testing.assert_allclose(np.asarray(stats[feat][k], float), v, atol=1e-5, err_msg=f"{feat} {k}")
        assert stats[feat]["count"] == [start]


def test_planned_state_without_a_replay_state(episodes, tmp_path):
    from rwsdk_export import Episode

    bare = [Episode(ep.episode_id, ep.demo, ep.trajectory, None) for ep in episodes[:2]]
    out = rwsdk.get_plugin("exporter", "lerobot").export(bare, tmp_path / "ds")
    info = json.loads((out / "meta/info.json").read_text())
    meta = json.loads((out / "meta/rwsdk.json").read_text())
    assert meta["state_source"] == "planned" and "observation.state" in meta["left_out"]
    assert "next.success" not in info["features"] and "next.done" in info["features"]
    data = pq.read_table(out / "data/chunk-000/file-000.parquet")
    state = np.array(data.column("observation.state").to_pylist())[: episodes[0].num_frames]
    np.testing.assert_allclose(state, episodes[0].trajectory.q, atol=1e-5)
    vel = np.array(data.column("observation.velocity").to_pylist())[: episodes[0].num_frames]
    np.testing.assert_allclose(vel, np.gradient(episodes[0].trajectory.q, episodes[0].trajectory.timestamps, axis=0), atol=1e-4)


def test_frame_rate_is_an_int_when_the_capture_is_nominally_one():
    from rwsdk_export.lerobot import frame_rate

    assert frame_rate(29.999504844504504) == 30 and isinstance(frame_rate(29.9995), int)  # the HOT3D excerpt's mean
    assert frame_rate(30.0000001) == 30 and frame_rate(120.0) == 120
    assert frame_rate(29.97) == 29.97 and frame_rate(12.5) == 12.5  # NTSC and half rates stay as they are


def test_mano_parameters_of_the_source_hand(episodes, tmp_path):
    import dataclasses

    from rwsdk_export import Episode

    rng = np.random.default_rng(7)
    ep = episodes[0]
    hand = ep.demo.hands[0]
    pose, betas = rng.normal(size=(ep.num_frames, 48)), rng.normal(size=10)
    demo = ep.demo.replace(hands=[dataclasses.replace(hand, mano_pose=pose, mano_betas=betas)])
    with_mano = Episode(ep.episode_id, demo, ep.trajectory, ep.report)
    mirrored = Episode(episodes[2].episode_id, episodes[2].demo, episodes[2].trajectory, episodes[2].report)
    out = rwsdk.get_plugin("exporter", "lerobot").export([with_mano, mirrored], tmp_path / "ds")
    data = pq.read_table(out / "data/chunk-000/file-000.parquet")
    got = np.array(data.column("observation.human.right_hand.mano_pose").to_pylist(), dtype=float)
    np.testing.assert_allclose(got[: ep.num_frames], pose, atol=1e-6)
    assert np.isnan(got[ep.num_frames :]).all()  # the mirrored episode has no right hand
    rows = pq.read_table(out / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    np.testing.assert_allclose(rows[0]["rwsdk/right_mano_betas"], betas)
    assert rows[1]["rwsdk/right_mano_betas"] is None and "observation.human.left_hand.mano_pose" not in data.column_names


def test_environment_state_is_the_trajectorys_objects_when_it_carries_them(episodes, tmp_path):
    """A trajectory whose box is 0.1 m off the demo's (a robot carrying it elsewhere) and a second object only it has:
    the columns are its poses, the layout gains the slot, meta/rwsdk.json and the feature say where they come from."""
    import dataclasses

    from rwsdk_export import Episode

    ep = episodes[0]
    box = ep.trajectory.objects[0]
    assert ep.objects_source == "trajectory"  # rwsdk.retarget gave the arm the demo's box on its frames
    poses = box.poses.copy()
    poses[:, 0, 3] += 0.1
    lid = rwsdk.ObjectTrack("lid", box.timestamps, poses)
    traj = dataclasses.replace(ep.trajectory, objects=(dataclasses.replace(box, poses=poses), lid))
    moved = Episode(ep.episode_id, ep.demo, traj, ep.report, ep.frames, replay_state=ep.replay_state)
    out = rwsdk.get_plugin("exporter", "lerobot").export([moved, episodes[1]], tmp_path / "ds", video_codec="h264")
    info = json.loads((out / "meta/info.json").read_text())
    feat = info["features"]["observation.environment_state"]
    assert feat["info"]["objects"] == ["box", "lid"] and feat["shape"] == [14]
    assert feat["info"]["source"].startswith("the trajectory's objects")
    assert json.loads((out / "meta/rwsdk.json").read_text())["objects"] == ["box", "lid"]
    data = pq.read_table(out / "data/chunk-000/file-000.parquet").to_pydict()
    cols = {k: np.array(v, dtype=float) for k, v in data.items()}
    c = _episode(cols, 0)
    np.testing.assert_allclose(c["observation.environment_state"][:, :3], poses[:, :3, 3], atol=1e-6)
    np.testing.assert_allclose(c["observation.environment_state"][:, 7:10], poses[:, :3, 3], atol=1e-6)
    assert c["observation.environment_state.valid"].all()
    other = _episode(cols, 1)  # the second episode has no lid: NaN, marked invalid
    assert np.isnan(other["observation.environment_state"][:, 7:]).all()
    ok = other["observation.environment_state.valid"]
    assert ok[:, 0].all() and not ok[:, 1].any()
    episodes_meta = pq.read_table(next((out / "meta/episodes").rglob("*.parquet"))).to_pydict()
    assert episodes_meta["rwsdk/objects_source"] == ["trajectory", "trajectory"]
