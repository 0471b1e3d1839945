"""The ``lerobot`` exporter: a LeRobot v3.0 dataset directory (parquet via pyarrow, MP4 per camera, ``meta/``).

Layout (LeRobot v3.0 documentation, "LeRobotDataset v3.0")::

    meta/info.json                                   schema, fps, totals, path templates, features
    meta/stats.json                                  per-feature min / max / mean / std / count
    meta/tasks.parquet                               index task (the sentence, as pandas writes it), column task_index
    meta/rwsdk.json                                  rwsdk's record: episode ids, joint units, frames, state source
    meta/episodes/chunk-000/file-000.parquet         one row per episode: length, tasks, data / video pointers, stats/*
    data/chunk-000/file-000.parquet                  frames of several episodes, concatenated
    videos/observation.images.<cam>/chunk-000/file-000.mp4   the episodes' frames, concatenated in the same order

Files roll over by size (``rwsdk_export.lerobot_files``): data, each camera's videos and ``meta/episodes``
independently, ``file-NNN`` up to ``chunks_size - 1`` in a ``chunk-NNN``.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from rwsdk.errors import MissingDependencyError, ValidationError
from rwsdk_export._common import check_episodes, commit_dir, staging_dir
from rwsdk_export.episode import UNITS, Episode, joint_units
from rwsdk_export.lerobot_columns import column, dataset_layout, episode_columns, features
from rwsdk_export.lerobot_files import assign_files, check_chunks_size, check_size_mb, groups
from rwsdk_export.lerobot_stats import array_stats, image_stats, merge_stats
from rwsdk_export.lerobot_video import check_codec, encode_segment, join_segments

CODEBASE_VERSION = "v3.0"
CHUNKS_SIZE = 1000  # LeRobot's defaults (DEFAULT_CHUNK_SIZE, DEFAULT_DATA_FILE_SIZE_IN_MB, ..._VIDEO_...)
DATA_FILES_SIZE_IN_MB = 100
VIDEO_FILES_SIZE_IN_MB = 200
DEFAULT_CODEC = "av1"  # as LeRobot (libsvtav1)
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
VIDEO_PATH = "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"
EPISODES_PATH = "meta/episodes/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
RWSDK_META = "meta/rwsdk.json"  # what LeRobot has no field for (ids, joint units, frames); LeRobot leaves it alone


def _check_uniform(eps: list[Episode]) -> None:
    """One embodiment, one frame rate and the same cameras (sizes even) across a dataset."""
    a = eps[0]
    for i, ep in enumerate(eps):
        f = f"lerobot.export.episodes[{i}]({ep.episode_id})"
        if ep.trajectory.joint_names != a.trajectory.joint_names:
            raise ValidationError(
                f"{f}.joint_names", f"{a.trajectory.joint_names} (one embodiment per dataset)", str(ep.trajectory.joint_names)
            )
        if abs(ep.fps - a.fps) > 1e-6 * a.fps:
            raise ValidationError(f"{f}.fps", f"{a.fps:.6g} Hz like episode 0", f"{ep.fps:.6g} Hz")
        if {c: v.shape[1:] for c, v in ep.frames.items()} != {c: v.shape[1:] for c, v in a.frames.items()}:
            raise ValidationError(
                f"{f}.frames", "the cameras and sizes of episode 0", str({c: v.shape for c, v in ep.frames.items()})
            )
        for c, v in ep.frames.items():
            if v.shape[1] % 2 or v.shape[2] % 2:
                raise ValidationError(f"{f}.frames[{c!r}]", "even height and width (yuv420p)", str(v.shape[1:3]))


class LeRobotExporter:
    """``export(episodes, out, ...)`` writes a LeRobot v3.0 dataset; file rollover by size as LeRobot's writer.

    All episodes must come from one embodiment (fixed feature shapes); the columns are
    :mod:`rwsdk_export.lerobot_columns`'s: ``observation.state`` the simulated replay's q where every episode
    recorded it (:attr:`rwsdk_export.Episode.replay_state`, else the planned q), ``observation.velocity``, ``action``
    the planned next-frame joint targets plus the gripper command, ``observation.ee_pose`` the planned TCP pose,
    ``observation.base_pose``, ``observation.environment_state`` every object's pose (with a ``.valid`` mask; the
    trajectory's objects where it carries them, else the demo's: :attr:`rwsdk_export.Episode.objects`),
    ``observation.human.<side>_hand.keypoints`` the source hands, ``observation.camera.<cam>.intrinsics`` /
    ``.extrinsics``, ``next.reward`` / ``next.success`` / ``next.done``. Joint names are the feature ``names``;
    units and frames are in each feature's ``info`` and in ``meta/rwsdk.json`` (ids, joint units, what was left
    out and why), places LeRobot keeps (it drops unknown ``info.json`` fields).

    Retimed episodes (a trajectory with ``metadata["source_time"]``, more frames than its demo) keep the dataset's
    one frame rate: ``source_timestamp`` [s since the demo's first frame] is the demo time each frame plays
    (equal to ``timestamp`` when not retimed), and each ``meta/episodes`` row has ``rwsdk/retimed``,
    ``rwsdk/stretch``, ``rwsdk/max_time_scale`` and ``rwsdk/source_frames`` (:attr:`rwsdk_export.Episode.retime`).
    """

    name = "lerobot"

    def export(
        self,
        episodes: Any,
        out: Path,
        overwrite: bool = False,
        robot_type: str | None = None,
        data_files_size_in_mb: float = DATA_FILES_SIZE_IN_MB,
        video_files_size_in_mb: float = VIDEO_FILES_SIZE_IN_MB,
        chunks_size: int = CHUNKS_SIZE,
        video_codec: str = DEFAULT_CODEC,
        **options: Any,
    ) -> Path:
        """Write the dataset to a staging directory and rename it to ``out``; returns ``out``.

        Args:
            data_files_size_in_mb: a data parquet file (and a ``meta/episodes`` file) takes episodes while their
                in-memory Arrow size stays at most this [MB]; then the next file starts.
            video_files_size_in_mb: an MP4 (per camera, independently) takes episodes while their encoded
                segments stay at most this [MB].
            chunks_size: files per ``chunk-NNN`` directory.
            video_codec: ``"av1"`` (libsvtav1, LeRobot's default) or ``"h264"`` (libx264); yuv420p.
        """
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise MissingDependencyError("pyarrow", "lerobot", "rwsdk-export") from None
        who = "lerobot.export"
        if options:
            raise ValidationError(f"{who}.options", f"only the documented options, not {sorted(options)}", str(options))
        data_mb = check_size_mb(data_files_size_in_mb, f"{who}.data_files_size_in_mb")
        video_mb = check_size_mb(video_files_size_in_mb, f"{who}.video_files_size_in_mb")
        chunks_size = check_chunks_size(chunks_size, f"{who}.chunks_size")
        eps = check_episodes(episodes, who)
        _check_uniform(eps)
        check_codec(video_codec, who, encode=bool(eps[0].frames))
        out = Path(out)
        tmp = staging_dir(out)
        try:
            self._write(pa, pq, tmp, eps, robot_type, data_mb, video_mb, chunks_size, video_codec)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        return commit_dir(tmp, out, overwrite)

    def _write(
        self,
        pa: Any,
        pq: Any,
        tmp: Path,
        eps: list[Episode],
        robot_type: str | None,
        data_mb: float,
        video_mb: float,
        chunks_size: int,
        video_codec: str,
    ) -> None:
        """The whole dataset under the staging directory ``tmp``."""
        lay = dataset_layout(eps)
        fps = frame_rate(eps[0].fps)
        units = joint_units(eps[0])
        feats = features(lay, eps[0], video_codec, fps, units)
        tasks = list(dict.fromkeys(ep.task for ep in eps))
        tables, rows, per_ep_stats = [], [], []
        start = 0
        for e, ep in enumerate(eps):
            n = ep.num_frames
            cols = episode_columns(ep, lay, e, start, tasks.index(ep.task), fps)
            tables.append(pa.table({k: column(pa, v, feats[k]) for k, v in cols.items()}))
            st = {k: array_stats(v) for k, v in cols.items()}
            st.update({f"observation.images.{c}": image_stats(fr) for c, fr in ep.frames.items()})
            per_ep_stats.append(st)
            t = ep.trajectory.timestamps
            betas = {h.side: h.mano_betas for h in ep.demo.hands}
            rows.append(
                {"episode_index": e, "tasks": [ep.task], "length": n, "dataset_from_index": start, "dataset_to_index": start + n}
                | {f"rwsdk/{k}": v for k, v in ep.retime.items()}
                | {
                    "rwsdk/episode_id": ep.episode_id,
                    "rwsdk/success": ep.success,
                    "rwsdk/objects": [o.name for o in ep.objects],
                    "rwsdk/objects_source": ep.objects_source,
                    "rwsdk/hand_sides": [h.side for h in ep.demo.hands],
                    "rwsdk/timestamp_deviation_s": float(np.abs((t - t[0]) - np.arange(n) / fps).max()),
                }
                | {f"rwsdk/{side}_mano_betas": _floats(betas.get(side)) for side in lay.hand_sides}
            )
            start += n
        where = assign_files([t.nbytes for t in tables], data_mb, chunks_size)
        for (chunk, file), members in groups(where).items():
            path = tmp / DATA_PATH.format(chunk_index=chunk, file_index=file)
            path.parent.mkdir(parents=True, exist_ok=True)
            pq.write_table(pa.concat_tables([tables[e] for e in members]), path)
        for row, (chunk, file) in zip(rows, where):
            row["data/chunk_index"], row["data/file_index"] = chunk, file
        for cam in eps[0].frames:
            self._videos(tmp, cam, eps, rows, fps, video_mb, chunks_size, video_codec)
        for row, st in zip(rows, per_ep_stats):
            for feat, s in st.items():
                for k, v in s.items():
                    row[f"stats/{feat}/{k}"] = np.asarray(v, dtype=np.float64).ravel().tolist()
        self._episodes_meta(pa, pq, tmp, rows, data_mb, chunks_size)
        pq.write_table(tasks_table(pa, tasks), tmp / "meta" / "tasks.parquet")
        stats = {feat: merge_stats([s[feat] for s in per_ep_stats]) for feat in per_ep_stats[0]}
        (tmp / "meta" / "stats.json").write_text(json.dumps(stats, indent=2))
        info = {
            "codebase_version": CODEBASE_VERSION,
            "robot_type": robot_type or eps[0].trajectory.embodiment,
            "total_episodes": len(eps),
            "total_frames": start,
            "total_tasks": len(tasks),
            "chunks_size": chunks_size,
            "data_files_size_in_mb": data_mb,
            "video_files_size_in_mb": video_mb,
            "fps": fps,
            "splits": {"train": f"0:{len(eps)}"},
            "data_path": DATA_PATH,
            "video_path": VIDEO_PATH if eps[0].frames else None,
            "features": feats,
        }
        (tmp / "meta" / "info.json").write_text(json.dumps(info, indent=2))
        rwsdk = {
            "units": UNITS,
            "joint_names": list(lay.joint_names),
            "joint_units": units,
            "frame": "canonical",
            "quaternion_order": "wxyz",
            "episode_ids": [ep.episode_id for ep in eps],
            "state_source": lay.state_source,
            "velocity_source": lay.velocity_source,
            "objects": list(lay.objects),
            "objects_source": lay.objects_source,
            "hand_sides": list(lay.hand_sides),
            "left_out": lay.left_out,
            "source_timestamp": "s since the demo's first frame: the demo time each frame plays (retimed arms "
            "play the demo slower; equal to timestamp otherwise)",
            "episode_columns": [k for k in rows[0] if k.startswith("rwsdk/")],
        }
        (tmp / RWSDK_META).write_text(json.dumps(rwsdk, indent=2))

    @staticmethod
    def _videos(
        tmp: Path,
        cam: str,
        eps: list[Episode],
        rows: list[dict[str, Any]],
        fps: float,
        limit_mb: float,
        chunks_size: int,
        codec: str,
    ) -> None:
        """The camera's MP4 files: one encoded segment per episode, grouped by size, joined by stream copy.

        Sets each row's ``videos/<key>/{chunk_index, file_index, from_timestamp, to_timestamp}`` [s], the
        episode's [from, to) span inside its file.
        """
        key = f"observation.images.{cam}"
        seg_dir = tmp / ".segments" / key
        segs = [seg_dir / f"episode-{e:06d}.mp4" for e in range(len(eps))]
        for ep, seg in zip(eps, segs):
            encode_segment(seg, ep.frames[cam], fps, codec)
        where = assign_files([s.stat().st_size for s in segs], limit_mb, chunks_size)
        for (chunk, file), members in groups(where).items():
            t = 0.0
            for e in members:
                n = eps[e].num_frames
                rows[e].update(
                    {
                        f"videos/{key}/chunk_index": chunk,
                        f"videos/{key}/file_index": file,
                        f"videos/{key}/from_timestamp": t,
                        f"videos/{key}/to_timestamp": t + n / fps,
                    }
                )
                t += n / fps
            path = tmp / VIDEO_PATH.format(video_key=key, chunk_index=chunk, file_index=file)
            if len(members) == 1:
                path.parent.mkdir(parents=True, exist_ok=True)
                os.replace(segs[members[0]], path)
            else:
                join_segments([segs[e] for e in members], path)
        shutil.rmtree(tmp / ".segments")

    @staticmethod
    def _episodes_meta(pa: Any, pq: Any, tmp: Path, rows: list[dict[str, Any]], limit_mb: float, chunks_size: int) -> None:
        """``meta/episodes`` parquet files, one row per episode, rolled over at ``limit_mb`` like the data files."""
        table = pa.Table.from_pylist(rows)
        where = assign_files([table.slice(i, 1).nbytes for i in range(len(rows))], limit_mb, chunks_size)
        table = table.append_column("meta/episodes/chunk_index", pa.array([w[0] for w in where], pa.int64()))
        table = table.append_column("meta/episodes/file_index", pa.array([w[1] for w in where], pa.int64()))
        for (chunk, file), members in groups(where).items():
            path = tmp / EPISODES_PATH.format(chunk_index=chunk, file_index=file)
            path.parent.mkdir(parents=True, exist_ok=True)
            pq.write_table(table.slice(members[0], len(members)), path)


FPS_ROUNDING = 1e-4  # relative: a real capture's mean rate (HOT3D: 29.9995 Hz) plays at the nominal int rate


def frame_rate(fps: float) -> int | float:
    """The dataset's rate: ``fps`` rounded to an int when within :data:`FPS_ROUNDING` of one (LeRobot's
    ``DatasetInfo.fps`` is an int; frames then play at ``k / fps``, the recorded clock stays in ``source_timestamp``
    and each episode's largest gap between the two is ``rwsdk/timestamp_deviation_s``), else as it is."""
    r = round(fps)
    return int(r) if r > 0 and abs(fps - r) <= FPS_ROUNDING * fps else fps


def tasks_table(pa: Any, tasks: list[str]) -> Any:
    """``meta/tasks.parquet`` as LeRobot writes it with pandas: the task sentences are the index (named ``task``),
    ``task_index`` the one column; the pandas metadata makes ``pd.read_parquet`` restore the index."""
    table = pa.table({"task_index": pa.array(range(len(tasks)), pa.int64()), "task": pa.array(tasks, pa.string())})
    cols = [
        {"name": "task_index", "field_name": "task_index", "pandas_type": "int64", "numpy_type": "int64", "metadata": None},
        {"name": "task", "field_name": "task", "pandas_type": "unicode", "numpy_type": "object", "metadata": None},
    ]
    pandas_meta = {
        "index_columns": ["task"],
        "column_indexes": [
            {"name": None, "field_name": None, "pandas_type": "unicode", "numpy_type": "object", "metadata": None}
        ],
        "columns": cols,
        "creator": {"library": "pyarrow", "version": pa.__version__},
        "pandas_version": "2.3.3",
    }
    return table.replace_schema_metadata({b"pandas": json.dumps(pandas_meta).encode()})


def _floats(x: Any) -> list[float] | None:
    return None if x is None else np.asarray(x, dtype=np.float64).ravel().tolist()
