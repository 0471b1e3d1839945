"""Retimed arm trajectories through the exporters: a fast generated demo (seed 1 at speed 2) makes Panda lag under
its joint velocity limits, ``retarget(demo, retime=True)`` slows it down (more frames than the demo, mapped back by
``metadata["source_time"]``), and every exporter writes the demo's object pose interpolated at those times."""

from __future__ import annotations

import dataclasses
import json
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest
from rwsdk_export import Episode
from rwsdk_export.episode import episode_arrays
from scipy.spatial.transform import Rotation, Slerp

import rwsdk
from rwsdk.core.resample import resample_demo
from rwsdk.errors import ValidationError

h5py = pytest.importorskip("h5py")
pq = pytest.importorskip("pyarrow.parquet")


@pytest.fixture(scope="module")
def retimed():
    """(canonical demo, retimed panda trajectory, the same demo retargeted without retiming)."""
    demo = rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=1, speed=2))[0]
    emb = rwsdk.get_embodiment("panda")
    traj = rwsdk.retarget(demo, emb, retime=True)
    info = traj.metadata["retime"]
    assert info["retimed"], info  # the premise: this demo is too fast for Panda's joints
    assert traj.num_frames > demo.num_frames
    return demo, traj, rwsdk.retarget(demo, emb)


def _expected_object(demo, src):
    """(M, 3) positions (linear) and (M, 4) (w, x, y, z) quaternions (scipy Slerp) of the demo's object at ``src``."""
    obj = demo.objects[0]
    assert obj.valid.all()
    t = demo.timestamps
    pos = np.stack([np.interp(src, t, obj.poses[:, i, 3]) for i in range(3)], axis=1)
    quat = Slerp(t, Rotation.from_matrix(obj.poses[:, :3, :3]))(src).as_quat(scalar_first=True)
    return pos, quat


def _same_rotation(q_a, q_b, atol):
    """Unit quaternions equal up to sign."""
    np.testing.assert_allclose(np.abs(np.sum(q_a * q_b, axis=1)), 1.0, atol=atol)


def test_episode_resamples_the_demo_at_source_time(retimed):
    demo, traj, _ = retimed
    ep = Episode("retimed", demo, traj)
    src = np.asarray(traj.metadata["source_time"])
    np.testing.assert_array_equal(ep.source_time, src)
    a = episode_arrays(ep)
    assert {len(v) for v in a.values()} == {traj.num_frames}
    pos, quat = _expected_object(demo, src)
    np.testing.assert_allclose(a["object_pos"], pos, atol=1e-12)
    _same_rotation(a["object_quat"], quat, 1e-12)
    aligned = ep.aligned_demo
    assert aligned.num_frames == traj.num_frames and np.array_equal(aligned.timestamps, traj.timestamps)
    hand = aligned.hand("right")
    src_hand = demo.hand("right")
    for k in (0, 8):  # wrist and index tip, linear in time
        for i in range(3):
            np.testing.assert_allclose(hand.keypoints[:, k, i], np.interp(src, demo.timestamps, src_hand.keypoints[:, k, i]))
    # segments hold the samples whose source frame (at or before) held them, as the simulator aligns them
    frame = np.clip(np.searchsorted(demo.timestamps, src + 1e-9, side="right") - 1, 0, demo.num_frames - 1)
    for label in ("hold", "approach"):
        mask = np.zeros(demo.num_frames, bool)
        for s in demo.segments:
            if s.label == label:
                mask[s.start : s.end] = True
        got = np.zeros(aligned.num_frames, bool)
        for s in aligned.segments:
            if s.label == label:
                got[s.start : s.end] = True
        np.testing.assert_array_equal(got, mask[frame])
    info = ep.retime
    assert info["retimed"] and info["source_frames"] == demo.num_frames
    assert info["stretch"] == pytest.approx((traj.timestamps[-1] - traj.timestamps[0]) / demo.duration)


def test_plain_episode_is_unchanged(retimed):
    demo, _, plain = retimed
    ep = Episode("plain", demo, plain)
    assert ep.aligned_demo is demo and ep.retime["retimed"] is False and ep.retime["stretch"] == 1.0
    np.testing.assert_array_equal(episode_arrays(ep)["source_time"], demo.timestamps)


@pytest.mark.parametrize(
    "source_time, match",
    [
        (lambda s: s[:-1], r"source_time.*shape"),
        (lambda s: np.where(np.arange(len(s)) == 5, np.nan, s), r"source_time.*finite"),
        (lambda s: s[::-1].copy(), r"source_time.*non-decreasing"),
        (lambda s: s + 0.5, r"source_time.*inside the demo's clock"),
        (lambda s: None, r"source_time.*frames like the demo"),
    ],
    ids=["short", "nan", "decreasing", "past-the-end", "missing"],
)
def test_bad_source_time_is_refused(retimed, source_time, match):
    demo, traj, _ = retimed
    meta = {k: v for k, v in traj.metadata.items() if k != "source_time"}
    bad = source_time(np.asarray(traj.metadata["source_time"]))
    if bad is not None:
        meta["source_time"] = bad.tolist()
    with pytest.raises(ValidationError, match=match):
        Episode("bad", demo, dataclasses.replace(traj, metadata=meta))


def test_resample_demo_invalid_frames_stay_missing(retimed):
    demo, traj, _ = retimed
    obj = demo.objects[0]
    valid = obj.valid.copy()
    valid[10] = False
    poses = np.where(valid[:, None, None], obj.poses, np.nan)
    gappy = demo.replace(objects=(dataclasses.replace(obj, poses=poses, valid=valid),))
    src = np.asarray(traj.metadata["source_time"])
    out = resample_demo(gappy, src, traj.timestamps).objects[0]
    t = demo.timestamps
    touching = (src > t[9] + 1e-9) & (src < t[11] - 1e-9)  # between frames 9 and 11, but not on 9 or 11
    assert touching.any()
    np.testing.assert_array_equal(out.valid, ~touching)
    assert np.isnan(out.poses[touching]).all() and np.isfinite(out.poses[~touching]).all()
    same = resample_demo(demo, t, t)  # at its own times: the demo itself
    np.testing.assert_array_equal(same.objects[0].poses[:, :3, 3], obj.poses[:, :3, 3])
    np.testing.assert_allclose(same.objects[0].poses, obj.poses, atol=1e-12)


def test_npz_hdf5_lerobot_record_the_retime(retimed, tmp_path):
    demo, traj, plain = retimed
    eps = [Episode("retimed", demo, traj), Episode("plain", demo, plain)]
    src = np.asarray(traj.metadata["source_time"])
    pos, quat = _expected_object(demo, src)
    m, n = traj.num_frames, demo.num_frames

    out = rwsdk.get_plugin("exporter", "npz").export(eps, tmp_path / "npz")
    with np.load(out / "retimed.npz", allow_pickle=False) as z:
        assert z["q"].shape[0] == z["timestamps"].shape[0] == m
        np.testing.assert_array_equal(z["source_time"], src)
        np.testing.assert_allclose(z["object_pos"], pos, atol=1e-12)
        _same_rotation(z["object_quat"], quat, 1e-12)
        assert json.loads(str(z["retime"]))["retimed"] is True
    with np.load(out / "plain.npz", allow_pickle=False) as z:
        np.testing.assert_array_equal(z["source_time"], z["timestamps"])
    index = {e["episode_id"]: e for e in json.loads((out / "index.json").read_text())["episodes"]}
    assert index["retimed"]["retimed"] and index["retimed"]["frames"] == m and index["retimed"]["source_frames"] == n
    assert not index["plain"]["retimed"] and index["plain"]["stretch"] == 1.0

    path = rwsdk.get_plugin("exporter", "hdf5").export(eps, tmp_path / "d.hdf5")
    with h5py.File(path, "r") as f:
        g = f["data/demo_0"]
        assert g.attrs["num_samples"] == m and g["actions"].shape[0] == m and bool(g.attrs["retimed"])
        assert g.attrs["source_frames"] == n and g.attrs["stretch"] == pytest.approx(traj.metadata["retime"]["stretch"])
        np.testing.assert_array_equal(g["obs/source_time"][()], src)
        obj = g["obs/object"][()]
        np.testing.assert_allclose(obj[:, :3], pos, atol=1e-12)
        _same_rotation(obj[:, 3:], quat, 1e-12)
        assert not bool(f["data/demo_1"].attrs["retimed"]) and f["data/demo_1"].attrs["num_samples"] == n

    ds = rwsdk.get_plugin("exporter", "lerobot").export(eps, tmp_path / "ds")
    info = json.loads((ds / "meta/info.json").read_text())
    assert info["features"]["source_timestamp"]["dtype"] == "float32" and info["total_frames"] == m + n
    data = pq.read_table(ds / "data/chunk-000/file-000.parquet")
    st = np.asarray(data.column("source_timestamp").to_pylist())
    np.testing.assert_allclose(st[:m], src - demo.timestamps[0], atol=1e-5)
    np.testing.assert_allclose(st[m:], demo.timestamps - demo.timestamps[0], atol=1e-5)
    env = np.asarray(data.column("observation.environment_state").to_pylist())[:m]
    np.testing.assert_allclose(env[:, :3], pos, atol=1e-6)
    _same_rotation(env[:, 3:], quat, 1e-6)
    rows = pq.read_table(ds / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    assert [r["length"] for r in rows] == [m, n]
    assert [r["rwsdk/retimed"] for r in rows] == [True, False] and [r["rwsdk/source_frames"] for r in rows] == [n, n]


def test_retimed_replay_renders_trajectory_frames_and_exports_video(retimed, tmp_path):
    from rwsdk_export.render import replay_with_frames

    if os.environ.get("MUJOCO_GL") not in ("egl", "osmesa"):
        pytest.skip(f"offscreen rendering needs MUJOCO_GL=egl/osmesa; it is {os.environ.get('MUJOCO_GL')!r}")
    import imageio_ffmpeg

    demo, traj, _ = retimed
    emb = rwsdk.get_embodiment("panda")
    sim = rwsdk.get_plugin("simulator", "mujoco")
    rep, frames = replay_with_frames(sim, emb, traj, demo, cameras=("third_person",), width=32, height=24)
    assert rep.success, rep.reason
    assert frames["third_person"].shape == (traj.num_frames, 24, 32, 3)
    ep = Episode("retimed", demo, traj, rep.to_dict(), frames)
    ds = rwsdk.get_plugin("exporter", "lerobot").export([ep], tmp_path / "ds", video_codec="h264")
    info = json.loads((ds / "meta/info.json").read_text())
    video = ds / info["video_path"].format(video_key="observation.images.third_person", chunk_index=0, file_index=0)
    gen = imageio_ffmpeg.read_frames(str(video))
    next(gen)
    assert sum(1 for _ in gen) == traj.num_frames == info["total_frames"]
