"""The ``lerobot`` exporter: a LeRobot v3.0 dataset directory (parquet via pyarrow, MP4 per camera, ``meta/``).

Layout (LeRobot v3.0 documentation, "LeRobotDataset v3.0")::

    meta/info.json                                   schema, fps, totals, path templates, features
    meta/stats.json                                  per-feature min / max / mean / std / count
    meta/tasks.parquet                               columns task (str), task_index (int64)
    meta/episodes/chunk-000/file-000.parquet         one row per episode: length, tasks, data / video pointers, stats/*
    data/chunk-000/file-000.parquet                  frames of several episodes, concatenated
    videos/observation.images.<cam>/chunk-000/file-000.mp4   the episodes' frames, concatenated in the same order
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from rwsdk.errors import MissingDependencyError, ValidationError
from rwsdk_export._common import check_episodes, commit_dir, staging_dir
from rwsdk_export.episode import UNITS, Episode, episode_arrays, joint_units
from rwsdk_export.lerobot_stats import array_stats, image_stats, merge_stats
from rwsdk_export.lerobot_video import CODEC, PIX_FMT, write_mp4

CODEBASE_VERSION = "v3.0"
CHUNKS_SIZE = 1000
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
VIDEO_PATH = "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"
EPISODES_PATH = "meta/episodes/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
INDEX_FEATURES = ("timestamp", "frame_index", "episode_index", "index", "task_index")


def _features(ep: Episode, with_object: bool) -> dict[str, dict[str, Any]]:
    names = list(ep.trajectory.joint_names)
    feats: dict[str, dict[str, Any]] = {
        "observation.state": {"dtype": "float32", "shape": [len(names)], "names": names},
        "action": {"dtype": "float32", "shape": [len(names) + 1], "names": [*names, "gripper"]},
        "observation.ee_pose": {"dtype": "float32", "shape": [7], "names": ["x", "y", "z", "qw", "qx", "qy", "qz"]},
    }
    if with_object:
        feats["observation.environment_state"] = {
            "dtype": "float32",
            "shape": [7],
            "names": ["x", "y", "z", "qw", "qx", "qy", "qz"],
        }
    for cam, fr in ep.frames.items():
        h, w = fr.shape[1:3]
        feats[f"observation.images.{cam}"] = {
            "dtype": "video",
            "shape": [h, w, 3],
            "names": ["height", "width", "channels"],
            "info": {
                "video.height": h,
                "video.width": w,
                "video.codec": CODEC,
                "video.pix_fmt": PIX_FMT,
                "video.is_depth_map": False,
                "video.fps": ep.fps,
                "video.channels": 3,
                "has_audio": False,
            },
        }
    for k in INDEX_FEATURES:
        feats[k] = {"dtype": "float32" if k == "timestamp" else "int64", "shape": [1], "names": None}
    return feats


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
    """``export(episodes, out, episodes_per_file=1000, robot_type=None)`` writes a LeRobot v3.0 dataset.

    All episodes must come from one embodiment (fixed feature shapes). ``observation.state`` is q, ``action``
    the next-frame joint targets plus the gripper command, ``observation.ee_pose`` the TCP pose and
    ``observation.environment_state`` the first object's pose (when finite on every frame of every episode).
    Joint names are the feature ``names``; units are in ``info.json["rwsdk"]``.
    """

    name = "lerobot"

    def export(
        self,
        episodes: Any,
        out: Path,
        overwrite: bool = False,
        episodes_per_file: int = 1000,
        robot_type: str | None = None,
        **options: Any,
    ) -> Path:
        """Write the dataset to a staging directory and rename it to ``out``; returns ``out``."""
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise MissingDependencyError("pyarrow", "lerobot", "rwsdk-export") from None
        eps = check_episodes(episodes, "lerobot.export")
        if episodes_per_file < 1:
            raise ValidationError("lerobot.export.episodes_per_file", ">= 1", str(episodes_per_file))
        _check_uniform(eps)
        out = Path(out)
        tmp = staging_dir(out)
        arrays = [episode_arrays(ep) for ep in eps]
        with_obj = all(np.isfinite(a["object_pos"]).all() and np.isfinite(a["object_quat"]).all() for a in arrays)
        feats = _features(eps[0], with_obj)
        tasks = list(dict.fromkeys(ep.task for ep in eps))
        fps = eps[0].fps
        rows, per_ep_stats, data_files = [], [], {}
        start = 0
        for e, (ep, a) in enumerate(zip(eps, arrays)):
            n = ep.num_frames
            chunk, file = divmod(e // episodes_per_file, CHUNKS_SIZE)
            cols = {
                "observation.state": a["q"],
                "action": a["action"],
                "observation.ee_pose": np.concatenate([a["ee_pos"], a["ee_quat"]], axis=1),
                "timestamp": (a["timestamps"] - a["timestamps"][0]).astype(np.float32),
                "frame_index": np.arange(n, dtype=np.int64),
                "episode_index": np.full(n, e, dtype=np.int64),
                "index": np.arange(start, start + n, dtype=np.int64),
                "task_index": np.full(n, tasks.index(ep.task), dtype=np.int64),
            }
            if with_obj:
                cols["observation.environment_state"] = np.concatenate([a["object_pos"], a["object_quat"]], axis=1)
            data_files.setdefault((chunk, file), []).append(cols)
            st = {k: array_stats(v) for k, v in cols.items()}
            st.update({f"observation.images.{c}": image_stats(fr) for c, fr in ep.frames.items()})
            per_ep_stats.append(st)
            row: dict[str, Any] = {
                "episode_index": e,
                "tasks": [ep.task],
                "length": n,
                "data/chunk_index": chunk,
                "data/file_index": file,
                "dataset_from_index": start,
                "dataset_to_index": start + n,
            }
            rows.append(row)
            start += n
        for (chunk, file), blocks in data_files.items():
            table = pa.table({k: _column(pa, np.concatenate([b[k] for b in blocks]), feats[k]) for k in blocks[0]})
            path = tmp / DATA_PATH.format(chunk_index=chunk, file_index=file)
            path.parent.mkdir(parents=True, exist_ok=True)
            pq.write_table(table, path)
        self._videos(tmp, eps, rows, fps)
        for row, st in zip(rows, per_ep_stats):
            row["meta/episodes/chunk_index"], row["meta/episodes/file_index"] = 0, 0
            for feat, s in st.items():
                for k, v in s.items():
                    row[f"stats/{feat}/{k}"] = np.asarray(v, dtype=np.float64).ravel().tolist()
        ep_path = tmp / EPISODES_PATH.format(chunk_index=0, file_index=0)
        ep_path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(pa.Table.from_pylist(rows), ep_path)
        pq.write_table(
            pa.table({"task": pa.array(tasks, pa.string()), "task_index": pa.array(range(len(tasks)), pa.int64())}),
            tmp / "meta" / "tasks.parquet",
        )
        stats = {feat: merge_stats([s[feat] for s in per_ep_stats]) for feat in per_ep_stats[0]}
        (tmp / "meta" / "stats.json").write_text(json.dumps(stats, indent=2))
        info = {
            "codebase_version": CODEBASE_VERSION,
            "robot_type": robot_type or eps[0].trajectory.embodiment,
            "total_episodes": len(eps),
            "total_frames": start,
            "total_tasks": len(tasks),
            "chunks_size": CHUNKS_SIZE,
            "data_files_size_in_mb": 100,
            "video_files_size_in_mb": 200,
            "fps": fps,
            "splits": {"train": f"0:{len(eps)}"},
            "data_path": DATA_PATH,
            "video_path": VIDEO_PATH if eps[0].frames else None,
            "features": feats,
            "rwsdk": {
                "units": UNITS,
                "joint_names": list(eps[0].trajectory.joint_names),
                "joint_units": joint_units(eps[0]),
                "frame": "canonical",
                "quaternion_order": "wxyz",
                "episode_ids": [ep.episode_id for ep in eps],
            },
        }
        (tmp / "meta" / "info.json").write_text(json.dumps(info, indent=2))
        return commit_dir(tmp, out, overwrite)

    @staticmethod
    def _videos(tmp: Path, eps: list[Episode], rows: list[dict[str, Any]], fps: float) -> None:
        """One MP4 per camera and data file; each episode's [from, to) timestamps inside it."""
        for cam in eps[0].frames:
            key = f"observation.images.{cam}"
            groups: dict[tuple[int, int], list[int]] = {}
            for e, row in enumerate(rows):
                groups.setdefault((row["data/chunk_index"], row["data/file_index"]), []).append(e)
            for (chunk, file), members in groups.items():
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
                write_mp4(path, [eps[e].frames[cam] for e in members], fps)


def _column(pa: Any, x: np.ndarray, feat: dict[str, Any]) -> Any:
    """A pyarrow column of the feature's dtype: fixed-size lists for vectors, scalars for shape [1]."""
    dtype = {"float32": pa.float32(), "int64": pa.int64()}[feat["dtype"]]
    if x.ndim == 1:
        return pa.array(x, type=dtype)
    flat = pa.array(x.astype(np.float32 if feat["dtype"] == "float32" else np.int64).ravel(), type=dtype)
    return pa.FixedSizeListArray.from_arrays(flat, x.shape[1])
