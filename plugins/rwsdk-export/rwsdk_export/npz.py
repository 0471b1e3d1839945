"""The ``npz`` exporter: one ``.npz`` per episode plus an ``index.json``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from rwsdk_export._common import check_episodes, commit_dir, staging_dir
from rwsdk_export.episode import UNITS, episode_arrays, joint_units, object_names


class NpzExporter:
    """``export(episodes, out)`` writes ``out/<episode_id>.npz`` and ``out/index.json``.

    Each file holds the arrays of :func:`rwsdk_export.episode_arrays` (``objects_pose`` (T, K, 7) per object of
    ``object_names``, the trajectory's objects where it carries them: ``objects_source``), ``joint_names`` and
    ``joint_units`` (str arrays), ``success`` (bool, False when not replayed), ``task``, ``report`` and ``retime``
    (JSON strings; ``retime`` is :attr:`rwsdk_export.Episode.retime`). A retimed episode has more frames than its
    demo; ``source_time`` (T,) [s] gives the demo time of each. ``index.json`` repeats ``retimed``, ``stretch``
    and ``source_frames`` per episode. Read back with ``numpy.load(path)``; no pickles.
    """

    name = "npz"

    def export(self, episodes: Any, out: Path, overwrite: bool = False, **options: Any) -> Path:
        """Write every episode; returns ``out``. Raises ValidationError on empty / duplicate / non-Episode input."""
        eps = check_episodes(episodes, "npz.export")
        out = Path(out)
        tmp = staging_dir(out)
        index = []
        for ep in eps:
            arrays = episode_arrays(ep)
            units = joint_units(ep)
            np.savez_compressed(
                tmp / f"{ep.episode_id}.npz",
                **arrays,
                joint_names=np.array(ep.trajectory.joint_names),
                joint_units=np.array(units),
                object_names=np.array(object_names(ep), dtype=str),
                objects_source=np.array(ep.objects_source),
                embodiment=np.array(ep.trajectory.embodiment),
                success=np.array(bool(ep.success)),
                task=np.array(ep.task),
                report=np.array(json.dumps(ep.report or {}, default=str)),
                metadata=np.array(json.dumps(ep.metadata, default=str)),
                retime=np.array(json.dumps(ep.retime)),
            )
            index.append(
                {
                    "episode_id": ep.episode_id,
                    "embodiment": ep.trajectory.embodiment,
                    "frames": ep.num_frames,
                    "success": ep.success,
                    "task": ep.task,
                    "file": f"{ep.episode_id}.npz",
                    **ep.retime,
                }
            )
        (tmp / "index.json").write_text(
            json.dumps({"format": "rwsdk-npz", "version": 1, "units": UNITS, "episodes": index}, indent=2)
        )
        return commit_dir(tmp, out, overwrite)
