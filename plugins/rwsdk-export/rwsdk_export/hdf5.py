"""The ``hdf5`` exporter: a robomimic-style HDF5 file (``data/demo_<i>`` groups) written with h5py."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from rwsdk.errors import MissingDependencyError, ValidationError
from rwsdk_export._common import check_episodes
from rwsdk_export.episode import UNITS, episode_arrays, joint_units, object_names

ROBOMIMIC_GYM_TYPE = 2  # robomimic.envs.env_base.EnvType.GYM_TYPE


def _next_obs(h5py: Any, obs: Any, nxt: Any) -> None:
    """``nxt[key][t] = obs[key][min(t + 1, T - 1)]`` for every key, as virtual datasets over ``obs`` (same file)."""
    for key, ds in obs.items():
        n = ds.shape[0]
        layout = h5py.VirtualLayout(shape=ds.shape, dtype=ds.dtype)
        src = h5py.VirtualSource(".", ds.name, shape=ds.shape)
        if n > 1:
            layout[: n - 1] = src[1:]
        layout[n - 1] = src[n - 1]
        nxt.create_virtual_dataset(key, layout)


class Hdf5Exporter:
    """``export(episodes, out)`` writes one ``.hdf5`` file in the robomimic layout.

    Layout::

        data/                     attrs: total (frames), env_args (JSON, below)
          demo_<i>/               attrs: num_samples, episode_id, embodiment, task, success, report (JSON),
                                  retimed, stretch, max_time_scale, source_frames (rwsdk_export.Episode.retime)
            actions   (T, n + 1)  next-frame joint targets + gripper command
            states    (T, n)      joint positions
            rewards   (T,)        1.0 on the last frame of a successful replay, else 0
            dones     (T,)        1 on the last frame
            obs/joint_pos (T, n), obs/gripper (T, 1), obs/eef_pos (T, 3) [m], obs/eef_quat (T, 4) (w, x, y, z),
            obs/object (T, 7 K) every object's position + quaternion (w, x, y, z), concatenated in the order of
                      the demo attribute ``object_names`` (robosuite's object-state key; the trajectory's objects
                      where it carries them, else the demo's; (T, 7) NaN without objects), obs/object_valid (T, K),
            obs/timestamps (T,) [s],
            obs/source_time (T,) [s] the demo time each frame plays (differs from timestamps when retimed),
            obs/<camera>_image (T, H, W, 3) uint8
            next_obs/<key>        obs/<key> one frame later (the last frame repeated): HDF5 virtual datasets
                                  over obs/<key>, so they take no space
        mask/train                 every demo name (bytes)
        mask/<embodiment>          the demos of one embodiment (robomimic's ``filter_by_attribute``)

    ``env_args`` holds what robomimic's ``EnvUtils`` reads: ``env_name`` (``rwsdk/<embodiment>``, or the names
    joined by ``+``), ``type`` (2, robomimic's ``EnvType.GYM_TYPE``: no robomimic environment replays rwsdk
    episodes, so train with rollouts off) and ``env_kwargs`` ({}), plus rwsdk's ``format``, ``version``,
    ``units`` and per embodiment its joint names and units.

    Episodes from several embodiments may share one file; each demo group records its joint names, and
    ``mask/<embodiment>`` selects one embodiment, whose actions all have one width (robomimic batches them). ``rwsdk
    run`` writes one file per embodiment (``export/hdf5/<embodiment>.hdf5``), which robomimic's defaults load.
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
        embs = list(dict.fromkeys(ep.trajectory.embodiment for ep in eps))
        env = {
            "env_name": "+".join(f"rwsdk/{e}" for e in embs),
            "type": ROBOMIMIC_GYM_TYPE,
            "env_kwargs": {},
            "format": "rwsdk-robomimic",
            "version": 2,
            "units": UNITS,
            "embodiments": {},
        }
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
                k = a["objects_pose"].shape[1]
                flat = a["objects_pose"].reshape(n, 7 * k) if k else np.concatenate([a["object_pos"], a["object_quat"]], axis=1)
                obs.create_dataset("object", data=flat, **kw)
                obs.create_dataset("object_valid", data=a["objects_valid"], **kw)
                obs.create_dataset("timestamps", data=a["timestamps"])
                obs.create_dataset("source_time", data=a["source_time"])
                for cam, fr in ep.frames.items():
                    obs.create_dataset(f"{cam}_image", data=fr, compression="gzip", chunks=(1, *fr.shape[1:]))
                _next_obs(h5py, obs, g.create_group("next_obs"))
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
                    object_names=json.dumps(object_names(ep)),
                    objects_source=ep.objects_source,
                    **ep.retime,
                )
                env["embodiments"][ep.trajectory.embodiment] = {
                    "joint_names": list(ep.trajectory.joint_names),
                    "joint_units": units,
                }
            data.attrs["total"] = total
            data.attrs["env_args"] = json.dumps(env)
            mask = f.create_group("mask")
            mask.create_dataset("train", data=np.array(names, dtype="S"))
            for e in embs:
                if e not in mask:  # an embodiment named "train" keeps mask/train (all demos)
                    mine = [n for n, ep in zip(names, eps) if ep.trajectory.embodiment == e]
                    mask.create_dataset(e, data=np.array(mine, dtype="S"))
        os.replace(tmp, out)
        return out
