"""LeRobot v3 exporter: size-based data / video / meta file rollover, chunk rollover, pointers, video codecs."""

from __future__ import annotations

import itertools
import json
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest
from rwsdk_export import Episode
from rwsdk_export.lerobot_files import MB, assign_files, next_file

import rwsdk
from rwsdk.errors import ValidationError

pq = pytest.importorskip("pyarrow.parquet")
pc = pytest.importorskip("pyarrow.compute")
imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")

KEY = "observation.images.third_person"
DATA_MB = 0.045  # about two episodes of ~120 frames (~20 KB of Arrow data each) per data file
VIDEO_MB = 0.12  # a few 64 x 48 segments per MP4


@pytest.fixture(scope="module")
def episodes():
    """Six real episodes: two rendered replays, each with its frames as rendered, inverted and shifted (so every
    episode's video is distinct)."""
    from rwsdk_export_testdata import rendered_episodes

    out = []
    for base in rendered_episodes():
        fr = base.frames["third_person"]
        for tag, f in (("plain", fr), ("inverted", 255 - fr), ("shifted", np.roll(fr, 16, axis=2))):
            out.append(Episode(f"{base.episode_id}__{tag}", base.demo, base.trajectory, base.report, {"third_person": f}))
    return out


def _decode(path):
    gen = imageio_ffmpeg.read_frames(str(path))
    w, h = next(gen)["size"]
    return np.stack([np.frombuffer(b, np.uint8).reshape(h, w, 3) for b in gen])


def _meta_rows(out):
    rows = []
    for path in sorted((out / "meta/episodes").glob("chunk-*/file-*.parquet")):
        chunk, file = int(path.parent.name[6:]), int(path.stem[5:])
        for r in pq.read_table(path).to_pylist():
            assert (r["meta/episodes/chunk_index"], r["meta/episodes/file_index"]) == (chunk, file)
            rows.append(r)
    return sorted(rows, key=lambda r: r["episode_index"])


def _check_sequence(where, chunks_size):
    """(chunk, file) pairs in order are 0/0 then successive next_file steps."""
    seq = sorted(set(where))
    assert seq[0] == (0, 0)
    for a, b in itertools.pairwise(seq):
        assert b == next_file(*a, chunks_size)


def test_assign_files_greedy_and_chunks():
    where = assign_files([40, 40, 40, 200, 10, 10], limit_mb=100 / MB, chunks_size=2)
    assert where == [(0, 0), (0, 0), (0, 1), (1, 0), (1, 1), (1, 1)]


def test_size_rollover_pointers_and_readback(episodes, tmp_path):
    exp = rwsdk.get_plugin("exporter", "lerobot")
    sizes = {"data_files_size_in_mb": DATA_MB, "video_files_size_in_mb": VIDEO_MB}
    out = exp.export(episodes, tmp_path / "ds", chunks_size=2, video_codec="h264", **sizes)
    info = json.loads((out / "meta/info.json").read_text())
    n_total = sum(ep.num_frames for ep in episodes)
    assert info["total_episodes"] == len(episodes) and info["total_frames"] == n_total
    assert (info["data_files_size_in_mb"], info["video_files_size_in_mb"], info["chunks_size"]) == (DATA_MB, VIDEO_MB, 2)
    assert info["features"][KEY]["info"]["video.codec"] == "h264"
    fps = info["fps"]
    rows = _meta_rows(out)
    assert [r["episode_index"] for r in rows] == list(range(len(episodes)))

    # data: several files across chunks, each episode where its row points, global indices contiguous
    data_where = [(r["data/chunk_index"], r["data/file_index"]) for r in rows]
    assert len(set(data_where)) >= 3 and max(c for c, _ in data_where) >= 1
    _check_sequence(data_where, 2)
    assert len(list((out / "data").glob("chunk-*/file-*.parquet"))) == len(set(data_where))
    tables = {w: pq.read_table(out / info["data_path"].format(chunk_index=w[0], file_index=w[1])) for w in set(data_where)}
    assert sum(t.num_rows for t in tables.values()) == n_total
    expect_from = 0
    for r, ep in zip(rows, episodes):
        assert (r["dataset_from_index"], r["dataset_to_index"]) == (expect_from, expect_from + ep.num_frames)
        expect_from = r["dataset_to_index"]
        t = tables[(r["data/chunk_index"], r["data/file_index"])]
        mine = t.filter(pc.equal(t.column("episode_index"), r["episode_index"]))
        assert mine.column("index").to_pylist() == list(range(r["dataset_from_index"], r["dataset_to_index"]))
        assert mine.column("frame_index").to_pylist() == list(range(ep.num_frames))
        np.testing.assert_allclose(np.array(mine.column("observation.state").to_pylist()), ep.trajectory.q, atol=1e-6)
    # greedy by in-memory Arrow size: every file within the limit (or a single episode), the next episode would not fit
    order = sorted(tables)
    for w in order:
        assert tables[w].nbytes <= DATA_MB * MB or len(set(tables[w].column("episode_index").to_pylist())) == 1
    for a, b in itertools.pairwise(order):
        first = tables[b].slice(0, episodes[tables[b].column("episode_index")[0].as_py()].num_frames)
        assert tables[a].nbytes + first.nbytes > DATA_MB * MB

    # video: files by encoded size, independent of the data files; frames per file match the timestamps
    vid_where = [(r[f"videos/{KEY}/chunk_index"], r[f"videos/{KEY}/file_index"]) for r in rows]
    assert len(set(vid_where)) >= 2 and vid_where != data_where
    _check_sequence(vid_where, 2)
    for w in sorted(set(vid_where)):
        path = out / info["video_path"].format(video_key=KEY, chunk_index=w[0], file_index=w[1])
        members = [e for e, x in enumerate(vid_where) if x == w]
        assert len(members) == 1 or path.stat().st_size <= VIDEO_MB * MB
        frames = _decode(path)
        assert len(frames) == sum(episodes[e].num_frames for e in members)
        t = 0.0
        for e in members:
            r, n = rows[e], episodes[e].num_frames
            assert r[f"videos/{KEY}/from_timestamp"] == pytest.approx(t)
            assert round((r[f"videos/{KEY}/to_timestamp"] - r[f"videos/{KEY}/from_timestamp"]) * fps) == n
            t = r[f"videos/{KEY}/to_timestamp"]
            k = round(r[f"videos/{KEY}/from_timestamp"] * fps)
            err = np.abs(frames[k : k + n].astype(float) - episodes[e].frames["third_person"]).mean()
            assert err < 5.0, (e, err)


def test_default_sizes_one_file_av1(episodes, tmp_path):
    out = rwsdk.get_plugin("exporter", "lerobot").export(episodes, tmp_path / "ds")
    info = json.loads((out / "meta/info.json").read_text())
    assert (info["data_files_size_in_mb"], info["video_files_size_in_mb"], info["chunks_size"]) == (100, 200, 1000)
    assert info["features"][KEY]["info"]["video.codec"] == "av1"
    assert [p.relative_to(out).as_posix() for p in sorted(out.rglob("*.parquet"))] == [
        "data/chunk-000/file-000.parquet",
        "meta/episodes/chunk-000/file-000.parquet",
        "meta/tasks.parquet",
    ]
    frames = _decode(out / info["video_path"].format(video_key=KEY, chunk_index=0, file_index=0))
    src = np.concatenate([ep.frames["third_person"] for ep in episodes])
    assert frames.shape == src.shape
    per_frame = np.abs(frames.astype(float) - src).reshape(len(src), -1).mean(axis=1)
    assert per_frame.max() < 8.0  # every frame in its place (a one-frame shift between episodes would be far off)


def test_bad_options(episodes, tmp_path):
    exp = rwsdk.get_plugin("exporter", "lerobot")
    for kw, match in (
        ({"data_files_size_in_mb": 0}, "positive size in MB"),
        ({"video_files_size_in_mb": "200"}, "positive size in MB"),
        ({"chunks_size": 0}, "files per chunk"),
        ({"video_codec": "vp9"}, "one of"),
        ({"episodes_per_file": 10}, "documented options"),
    ):
        with pytest.raises(ValidationError, match=match):
            exp.export(episodes[:1], tmp_path / "x", **kw)
    assert list(tmp_path.iterdir()) == []  # refused before anything is written


def test_meta_episodes_roll_over_with_the_data_limit(episodes, tmp_path):
    """A limit below one episode: one episode per data file, and the meta/episodes rows split over files too."""
    no_video = [Episode(ep.episode_id, ep.demo, ep.trajectory, ep.report) for ep in episodes]
    out = rwsdk.get_plugin("exporter", "lerobot").export(no_video, tmp_path / "ds", data_files_size_in_mb=0.004)
    info = json.loads((out / "meta/info.json").read_text())
    assert info["video_path"] is None and info["data_files_size_in_mb"] == 0.004
    rows = _meta_rows(out)
    meta_where = [(r["meta/episodes/chunk_index"], r["meta/episodes/file_index"]) for r in rows]
    assert len(set(meta_where)) > 1
    _check_sequence(meta_where, 1000)
    assert [(r["data/chunk_index"], r["data/file_index"]) for r in rows] == [(0, i) for i in range(len(episodes))]
    for r in rows:
        t = pq.read_table(out / info["data_path"].format(chunk_index=0, file_index=r["data/file_index"]))
        assert t.column("index").to_pylist() == list(range(r["dataset_from_index"], r["dataset_to_index"]))
