"""Runs inside the isolated LeRobot environment (:mod:`rwsdk_export.lerobot_env`): load a dataset with LeRobot 0.6.1.

``python lerobot_worker.py ROOT OUT [BACKEND [STRIDE]]`` opens ``LeRobotDataset(repo_id, root=ROOT)`` (LeRobot's own reader,
its own video decoders, its 1e-4 s timestamp tolerance), reads every item (which decodes every frame of every
episode; every STRIDE-th item with STRIDE > 1) and writes to the folder OUT:

- ``report.json``: LeRobot's view of the metadata (fps and its type, totals, features, tasks, the task index LeRobot
  finds for each sentence, episode boundaries, stats), the video backend, the warnings LeRobot logged, and the
  items that failed (index and error) instead of stopping at the first;
- ``items.npz``: each item key stacked over the dataset (images as (N, H, W, 3) uint8, the rest as LeRobot returns
  them), plus ``task`` (the sentence LeRobot gives each item).

It never imports rwsdk (which lives in the other environment); numpy, torch and lerobot are the environment's.
"""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path

REPO_ID = "rwsdk/export-check"


class _Collect(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(f"{record.name}: {record.getMessage()}"[:400])


def _plain(x):
    import numpy as np

    if hasattr(x, "numpy"):
        x = x.numpy()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x


def main(root: str, out: str, backend: str | None = None, stride: int = 1) -> int:
    import numpy as np

    collect = _Collect()
    logging.getLogger().addHandler(collect)
    import lerobot
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset(REPO_ID, root=root, video_backend=backend)
    meta = ds.meta
    tasks = list(meta.tasks.index) if meta.tasks is not None else []
    eps = meta.episodes
    report = {
        "lerobot": lerobot.__version__,
        "video_backend": ds._video_backend,
        "tolerance_s": ds.tolerance_s,
        "fps": meta.fps,
        "fps_type": type(meta.fps).__name__,
        "total_episodes": meta.total_episodes,
        "total_frames": meta.total_frames,
        "len": len(ds),
        "num_episodes": ds.num_episodes,
        "camera_keys": list(meta.camera_keys),
        "video_keys": list(meta.video_keys),
        "features": {k: {"dtype": v["dtype"], "shape": list(v["shape"])} for k, v in meta.features.items()},
        "tasks": tasks,
        "task_index_of": {t: meta.get_task_index(t) for t in tasks},
        "episodes": {
            k: list(eps[k])
            for k in ("episode_index", "length", "dataset_from_index", "dataset_to_index")
            if k in eps.column_names
        },
        "stats": _plain(meta.stats),
        "errors": [],
    }
    items: dict[str, list] = {}
    for i in range(0, len(ds), stride):
        try:
            item = ds[i]
        except Exception as exc:  # every failing frame is reported, not only the first
            report["errors"].append({"index": i, "error": f"{type(exc).__name__}: {exc}"})
            continue
        for k, v in item.items():
            if k in meta.camera_keys:
                v = (v.permute(1, 2, 0).clamp(0, 1).numpy() * 255).round().astype(np.uint8)
            elif hasattr(v, "numpy"):
                v = v.numpy()
            items.setdefault(k, []).append(v)
        items.setdefault("_index", []).append(i)
    report["warnings"] = collect.messages
    Path(out).mkdir(parents=True, exist_ok=True)
    arrays = {k: np.asarray(v) if k != "task" else np.asarray(v, dtype=str) for k, v in items.items()}
    np.savez(Path(out) / "items.npz", **arrays)
    (Path(out) / "report.json").write_text(json.dumps(report, indent=1, default=str))
    return 0


if __name__ == "__main__":
    backend = sys.argv[3] if len(sys.argv) > 3 and sys.argv[3] != "default" else None
    sys.exit(main(sys.argv[1], sys.argv[2], backend, int(sys.argv[4]) if len(sys.argv) > 4 else 1))
