"""An episode: one demo retargeted to one embodiment, its replay report and optional rendered frames.

A retimed trajectory (``rwsdk.retarget(demo, arm, retime=True)``, :mod:`rwsdk.embodiments.arm.retime`) has
more frames than its demo and maps each back to the demo's clock through ``metadata["source_time"]``; the
episode then exports the demo resampled at those times (:attr:`Episode.aligned_demo`), so every per-frame array
has the trajectory's length.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import matrix_to_quat_wxyz
from rwsdk.core.demo import HOIDemo
from rwsdk.core.object import ObjectTrack
from rwsdk.core.resample import check_source_time, resample_demo
from rwsdk.core.trajectory import RobotTrajectory
from rwsdk.errors import ValidationError
from rwsdk_export.replay_state import check_replay_state


@dataclass(frozen=True, eq=False)
class Episode:
    """What an exporter writes.

    Attributes:
        episode_id: unique, filesystem-safe id, e.g. ``"demo3__panda__mirror0"``.
        demo: the (canonical) demo the trajectory was retargeted from, as recorded.
        trajectory: the robot trajectory: T frames like the demo, or a retimed one whose
            ``metadata["source_time"]`` (T,) [s] gives the demo time each frame plays (any length).
        report: the simulator's replay report as a dict (``success``, ``mode``, ...), or None if not replayed.
        frames: camera name -> (T, H, W, 3) uint8 rendered RGB frames, optional.
        task: task text (defaults to the demo's task).
        metadata: augmentation chain, source file, anything worth keeping (JSON-ready).
        replay_state: what the simulated replay observed, from :class:`rwsdk_export.replay_state.ReplayRecorder`:
            ``q`` / ``qd`` (T, n) the simulated joint state, ``camera/<name>/intrinsics`` (3, 3) [px] and
            ``camera/<name>/pose`` (T, 4, 4) (OpenCV axes, canonical frame); empty when not recorded.
    """

    episode_id: str
    demo: HOIDemo
    trajectory: RobotTrajectory
    report: dict[str, Any] | None = None
    frames: dict[str, NDArray[np.uint8]] = field(default_factory=dict)
    task: str = ""
    metadata: dict[str, Any] = field(default_factory=dict)
    replay_state: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    _aligned: HOIDemo = field(init=False, repr=False)
    _source_time: NDArray[np.float64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        f = f"Episode({self.episode_id})"
        if not self.episode_id or any(c in self.episode_id for c in "/\\ \t\n"):
            raise ValidationError(f"{f}.episode_id", "a non-empty id without slashes or spaces", repr(self.episode_id))
        n = self.trajectory.num_frames
        src = self.trajectory.metadata.get("source_time")
        if src is None:
            if self.demo.num_frames != n:
                raise ValidationError(
                    f"{f}.trajectory.metadata['source_time']",
                    f"the demo time of each of the {n} trajectory frames (a retimed trajectory), "
                    f"or {self.demo.num_frames} frames like the demo",
                    f"{n} frames and no source_time",
                )
            aligned, source = self.demo, self.demo.timestamps
        else:
            source = check_source_time(f"{f}.trajectory.metadata['source_time']", src, n, self.demo.timestamps)
            same = self.demo.num_frames == n and np.array_equal(source, self.demo.timestamps)
            aligned = self.demo if same else resample_demo(self.demo, source, self.trajectory.timestamps)
        object.__setattr__(self, "_aligned", aligned)
        object.__setattr__(self, "_source_time", source)
        for cam, fr in self.frames.items():
            arr = np.asarray(fr)
            if arr.dtype != np.uint8 or arr.ndim != 4 or arr.shape[0] != n or arr.shape[3] != 3:
                raise ValidationError(f"{f}.frames[{cam!r}]", f"({n}, H, W, 3) uint8", f"{arr.shape} {arr.dtype}")
        if self.replay_state:
            state = check_replay_state(self.replay_state, n, len(self.trajectory.joint_names), f"{f}.replay_state")
            object.__setattr__(self, "replay_state", state)
        if not self.task:
            object.__setattr__(self, "task", self.demo.task or "")
        object.__setattr__(self, "frames", {str(k): np.asarray(v) for k, v in self.frames.items()})

    @property
    def num_frames(self) -> int:
        return self.trajectory.num_frames

    @property
    def aligned_demo(self) -> HOIDemo:
        """The demo on the trajectory's frames: ``demo`` itself, or for a retimed trajectory ``demo`` resampled at
        ``source_time`` (:func:`rwsdk.core.resample.resample_demo`), stamped with the trajectory's timestamps."""
        return self._aligned

    @property
    def source_time(self) -> NDArray[np.float64]:
        """(T,) [s] the demo time each trajectory frame plays (the demo's timestamps when not retimed)."""
        return self._source_time

    @property
    def retime(self) -> dict[str, Any]:
        """Per-episode record of the retime (JSON-ready): ``retimed`` (bool: the frames play the demo at other
        times than its own), ``stretch`` (trajectory duration over the demo's), ``max_time_scale`` (largest local
        slow-down factor) and ``source_frames`` (the demo's frame count); 1.0 factors when not retimed."""
        retimed = self._aligned is not self.demo
        out = {"retimed": retimed, "stretch": 1.0, "max_time_scale": 1.0, "source_frames": self.demo.num_frames}
        if retimed:
            info = self.trajectory.metadata.get("retime") or {}
            t, d = self.trajectory.timestamps, self.demo.duration
            scale = self.trajectory.metadata.get("time_scale")
            out["stretch"] = float(info.get("stretch", (t[-1] - t[0]) / d if d > 0 else 1.0))
            out["max_time_scale"] = float(info.get("max_scale", max(scale) if scale is not None and len(scale) else 1.0))
        return out

    @property
    def fps(self) -> float:
        """Mean frame rate [Hz] of the trajectory."""
        t = self.trajectory.timestamps
        return float((len(t) - 1) / (t[-1] - t[0])) if len(t) > 1 and t[-1] > t[0] else 0.0

    @property
    def success(self) -> bool | None:
        return None if self.report is None else bool(self.report.get("success"))

    @property
    def objects(self) -> tuple[ObjectTrack, ...]:
        """The objects on the trajectory's frames that the exporters write: the trajectory's own
        (``RobotTrajectory.objects``, where the robot handles them) when it carries any, else the demo's
        (:attr:`aligned_demo`); :attr:`objects_source` says which."""
        return self.trajectory.objects or self.aligned_demo.objects

    @property
    def objects_source(self) -> str:
        """``"trajectory"`` (the retargeted objects), ``"demo"`` (the human demo's tracks) or ``"none"``."""
        return "trajectory" if self.trajectory.objects else "demo" if self.aligned_demo.objects else "none"


def episode_arrays(ep: Episode) -> dict[str, NDArray[Any]]:
    """The per-frame arrays every exporter writes, with fixed names.

    Returns:
        ``timestamps`` (T,) [s]; ``q`` (T, n) joint positions [rad or m] (``ep.trajectory.joint_names``);
        ``source_time`` (T,) [s] the demo time each frame plays (:attr:`Episode.source_time`; equal to
        ``timestamps`` unless the trajectory was retimed); ``action`` (T, n + 1): next-frame joint position
        targets (last frame repeated) and the gripper command in [0, 1] (0 open; zeros when the trajectory has
        none); ``gripper`` (T,) [0, 1]; ``ee_pos`` (T, 3) [m]
        and ``ee_quat`` (T, 4) (w, x, y, z) TCP pose in the canonical frame (NaN when the trajectory has no
        EE poses); ``object_pos`` (T, 3) [m] and ``object_quat`` (T, 4) of the first of :attr:`Episode.objects`
        (the trajectory's objects, else the demo's on the trajectory's frames: interpolated at ``source_time`` when
        retimed; NaN where invalid or absent); ``objects_pose`` (T, K, 7) every object's position [m] and
        (w, x, y, z) quaternion, in the order of :func:`object_names` (NaN where invalid), ``objects_valid`` (T, K).
    """
    tr = ep.trajectory
    n = tr.num_frames
    q = tr.q
    nxt = np.concatenate([q[1:], q[-1:]], axis=0)
    grip = np.zeros(n) if tr.gripper is None else tr.gripper
    out: dict[str, NDArray[Any]] = {"timestamps": tr.timestamps, "source_time": ep.source_time, "q": q, "gripper": grip}
    out["action"] = np.concatenate([nxt, grip[:, None]], axis=1)
    out["ee_pos"], out["ee_quat"] = _pos_quat(tr.ee_poses, n)
    objects = ep.objects
    out["objects_pose"] = np.full((n, len(objects), 7), np.nan)
    out["objects_valid"] = np.zeros((n, len(objects)), bool)
    for i, obj in enumerate(objects):
        poses = np.where(obj.valid[:, None, None], obj.poses, np.nan)
        pos, quat = _pos_quat(poses, n)
        out["objects_pose"][:, i] = np.concatenate([pos, quat], axis=1)
        out["objects_valid"][:, i] = np.isfinite(pos).all(axis=1)
    out["object_pos"] = out["objects_pose"][:, 0, :3] if objects else np.full((n, 3), np.nan)
    out["object_quat"] = out["objects_pose"][:, 0, 3:] if objects else np.full((n, 4), np.nan)
    return out


def object_names(ep: Episode) -> list[str]:
    """Names of :attr:`Episode.objects`, in the order of ``objects_pose``'s second axis."""
    return [o.name for o in ep.objects]


def _pos_quat(poses: NDArray[np.float64] | None, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(T, 3) positions and (T, 4) (w, x, y, z) quaternions of (T, 4, 4) poses; NaN rows where a pose is NaN."""
    pos, quat = np.full((n, 3), np.nan), np.full((n, 4), np.nan)
    if poses is None:
        return pos, quat
    ok = np.isfinite(poses).all(axis=(1, 2))
    pos[ok] = poses[ok, :3, 3]
    for i in np.flatnonzero(ok):
        quat[i] = matrix_to_quat_wxyz(poses[i, :3, :3])
    return pos, quat


UNITS = {
    "timestamps": "s",
    "source_time": "s, the demo's clock: the demo time each frame plays (differs from timestamps when retimed)",
    "q": "rad (revolute) / m (prismatic), per joint_names; a floating base: m (x, y, z) and 1 (unit quaternion w, x, y, z)",
    "action": "next-frame joint targets as q, last column gripper command [0 open, 1 closed]",
    "gripper": "[0 open, 1 closed]",
    "ee_pos": "m, canonical frame",
    "ee_quat": "(w, x, y, z), canonical frame",
    "object_pos": "m, canonical frame",
    "object_quat": "(w, x, y, z), canonical frame",
    "objects_pose": "per object (object_names): x, y, z [m] and a unit quaternion (w, x, y, z), canonical frame",
    "objects_valid": "bool per object",
}


def joint_units(ep: Episode) -> list[str]:
    """Unit of each column of ``q``: ``rad`` (revolute / hinge) or ``m`` (prismatic / slide), from the model files.

    ``ep.metadata["joint_units"]`` wins when set. Otherwise the model files of the embodiment's posed model
    (``posed_model(trajectory)``, which every kind offers: an arm's file, a hand's, a humanoid's, a composite's
    arm and attached hand) are parsed (URDF or MJCF joint ``type``), plus the gripper MJCF an arm's spec names
    (the ``[gripper] source`` contract of rwsdk-mujoco) when the gripper is not in the model file. The 7 floating-base
    columns a trajectory lists in ``metadata["base_columns"]`` (a humanoid's) are ``m`` (x, y, z) and ``1`` (the unit
    quaternion w, x, y, z). A column none of these declares is ``"unknown"`` with a warning.
    """
    given = ep.metadata.get("joint_units")
    names = tuple(ep.trajectory.joint_names)
    if isinstance(given, (list, tuple)) and len(given) == len(names):
        return [str(u) for u in given]
    key = (ep.trajectory.embodiment, names)
    if key not in _UNITS:  # one parse per embodiment and column set: the files do not depend on the frames
        _UNITS[key] = _units_of(ep.trajectory)
    return list(_UNITS[key])


_UNITS: dict[tuple[str, tuple[str, ...]], tuple[str, ...]] = {}
BASE_UNITS = ("m", "m", "m", "1", "1", "1", "1")  # floating base: position, then unit quaternion (w, x, y, z)


def _units_of(trajectory: RobotTrajectory) -> tuple[str, ...]:
    import xml.etree.ElementTree as ET

    from rwsdk.retargeting import get_embodiment

    embodiment, names = trajectory.embodiment, tuple(trajectory.joint_names)
    emb = get_embodiment(embodiment)
    files = [Path(part.source_path) for part in emb.posed_model(trajectory).parts]
    gripper = getattr(getattr(emb, "spec", None), "gripper", None)
    if gripper is not None:
        from rwsdk_mujoco import gripper_file

        extra = gripper_file(gripper)
        if extra is not None:
            files.append(Path(extra))
    types: dict[str | None, str] = {}
    for f in files:
        types.update({j.get("name"): j.get("type", "hinge") for j in ET.parse(f).getroot().iter("joint")})
    base = tuple(trajectory.metadata.get("base_columns") or ())
    base_units = dict(zip(base, BASE_UNITS)) if len(base) == len(BASE_UNITS) else {}
    out = []
    for n in names:
        t = types.get(n)
        if n in base_units:
            out.append(base_units[n])
        elif t is None:
            warnings.warn(
                f"joint {n!r} of {embodiment} is not declared in {[str(f) for f in files]}: unit unknown",
                UserWarning,
                stacklevel=4,
            )
            out.append("unknown")
        else:
            out.append("m" if t in ("prismatic", "slide") else "rad")
    return tuple(out)
