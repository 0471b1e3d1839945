"""The ``hdf5`` exporter: a robomimic-style HDF5 file (``data/demo_<i>`` groups) written with h5py."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from rwsdk.errors import MissingDependencyError, ValidationError
from rwsdk_export._common import check_episodes
from rwsdk_export.episode import UNITS, episode_arrays, joint_units


class Hdf5Exporter:
    """``export(episodes, out)`` writes one ``.hdf5`` file in the robomimic layout.

    Layout::

        data/                     attrs: total (frames), env_args (JSON: embodiments, units, joint names)
          demo_<i>/               attrs: num_samples, episode_id, embodiment, task, success, report (JSON),
                                  retimed, stretch, max_time_scale, source_frames (rwsdk_export.Episode.retime)
            actions   (T, n + 1)  next-frame joint targets + gripper command
            states    (T, n)      joint positions
            rewards   (T,)        1.0 on the last frame of a successful replay, else 0
            dones     (T,)        1 on the last frame
            obs/joint_pos (T, n), obs/gripper (T, 1), obs/eef_pos (T, 3) [m], obs/eef_quat (T, 4) (w, x, y, z),
            obs/object (T, 7) first object position + quaternion, obs/timestamps (T,) [s],
            obs/source_time (T,) [s] the demo time each frame plays (differs from timestamps when retimed)
        mask/train                 demo names (bytes)

    Episodes from several embodiments may share one file; each demo group records its joint names.
    """

    name = "hdf5"

    def export(self, episodes: Any, out: Path, overwrite: bool = False, compression: str | None = "gzip", **options: Any) -> Path:
        """Write the file atomically (temp file + rename); returns ``out``."""
        try:
            import h5py
        except ImportError as exc:
            raise MissingDependencyError("h5py", "hdf5", "rwsdk-export") from exc
        eps = check_episodes(episodes, "hdf5.export")
        out = Path(out)
        if out.exists() and not overwrite:
            raise ValidationError("hdf5.export.out", "a path that does not exist (or overwrite=True)", str(out))
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(f".{out.name}.tmp{os.getpid()}")
        env = {"format": "rwsdk-robomimic", "version": 1, "units": UNITS, "embodiments": {}}
        total = 0
        with h5py.File(tmp, "w") as f:
            data = f.create_group("data")
            names = []
            for i, ep in enumerate(eps):
                a = episode_arrays(ep)
                g = data.create_group(f"demo_{i}")
                n = ep.num_frames
                total += n
                names.append(f"demo_{i}")
                kw = {"compression": compression} if compression else {}
                g.create_dataset("actions", data=a["action"], **kw)
                g.create_dataset("states", data=a["q"], **kw)
                rewards = np.zeros(n)
                rewards[-1] = 1.0 if ep.success else 0.0
                dones = np.zeros(n, dtype=np.int64)
                dones[-1] = 1
                g.create_dataset("rewards", data=rewards)
                g.create_dataset("dones", data=dones)
                obs = g.create_group("obs")
                obs.create_dataset("joint_pos", data=a["q"], **kw)
                obs.create_dataset("gripper", data=a["gripper"][:, None], **kw)
                obs.create_dataset("eef_pos", data=a["ee_pos"], **kw)
                obs.create_dataset("eef_quat", data=a["ee_quat"], **kw)
                obs.create_dataset("object", data=np.concatenate([a["object_pos"], a["object_quat"]], axis=1), **kw)
                obs.create_dataset("timestamps", data=a["timestamps"])
                obs.create_dataset("source_time", data=a["source_time"])
                for cam, fr in ep.frames.items():
                    obs.create_dataset(f"{cam}_image", data=fr, compression="gzip", chunks=(1, *fr.shape[1:]))
                units = joint_units(ep)
                g.attrs.update(
                    num_samples=n,
                    episode_id=ep.episode_id,
                    embodiment=ep.trajectory.embodiment,
                    task=ep.task,
                    success=bool(ep.success),
                    report=json.dumps(ep.report or {}, default=str),
                    joint_names=json.dumps(list(ep.trajectory.joint_names)),
                    joint_units=json.dumps(units),
                    **ep.retime,
                )
                env["embodiments"][ep.trajectory.embodiment] = {
                    "joint_names": list(ep.trajectory.joint_names),
                    "joint_units": units,
                }
            data.attrs["total"] = total
            data.attrs["env_args"] = json.dumps(env)
            f.create_group("mask").create_dataset("train", data=np.array(names, dtype="S"))
        os.replace(tmp, out)
        return out
