"""Robot joint trajectories with their operational-space labels and quality flags."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.core.object import ObjectTrack
from rwsdk.core.resample import check_source_time, resample_poses
from rwsdk.core.validation import as_array, check_finite, check_poses, check_timestamps
from rwsdk.errors import ValidationError


@dataclass(frozen=True, eq=False)
class RobotTrajectory:
    """A retargeted trajectory of one embodiment.

    Attributes:
        embodiment: embodiment plugin name, e.g. ``"ur5e"``.
        joint_names: n actuated joint names, in the order of the columns of ``q``.
        timestamps: (T,) [s].
        q: (T, n) joint positions [rad or m], always finite.
        qd: optional (T, n) joint velocities.
        ee_poses: optional (T, 4, 4) end-effector (TCP) poses reached, in the canonical frame.
        targets: optional (T, 4, 4) TCP poses asked for (NaN on frames without a target), so
            the residuals can be re-checked with an independent FK.
        gripper: optional (T,) gripper command in [0, 1] (0 open).
        pos_residual: (T,) [m] target-vs-reached TCP position error (NaN where no target).
        rot_residual: (T,) [rad] orientation error (NaN where no target).
        converged: (T,) bool, the solver met its tolerance on this frame.
        limit_violation: (T,) bool, some joint outside its limits.
        self_collision: (T,) bool, some collision pair in contact.
        metadata: backend, solver settings, source demo, and anything else worth keeping.
        objects: the demo's objects over the same T frames, posed in the trajectory's frame (the
            robot's world / canonical frame), so replays, renders and exporters show what the robot
            handles. Names are unique; each track's timestamps equal ``timestamps``.
    """

    embodiment: str
    joint_names: tuple[str, ...]
    timestamps: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64] | None = None
    ee_poses: NDArray[np.float64] | None = None
    gripper: NDArray[np.float64] | None = None
    pos_residual: NDArray[np.float64] | None = None
    rot_residual: NDArray[np.float64] | None = None
    converged: NDArray[np.bool_] | None = None
    limit_violation: NDArray[np.bool_] | None = None
    self_collision: NDArray[np.bool_] | None = None
    metadata: dict[str, Any] = field(default_factory=dict)
    targets: NDArray[np.float64] | None = None
    objects: tuple[ObjectTrack, ...] = ()

    def __post_init__(self) -> None:
        f = f"RobotTrajectory({self.embodiment}).%s"
        names = tuple(str(n) for n in self.joint_names)
        if len(set(names)) != len(names):
            raise ValidationError(f % "joint_names", "unique names", repr(names))
        t = as_array(f % "timestamps", self.timestamps, (None,))
        check_timestamps(f % "timestamps", t)
        n = len(t)
        q = as_array(f % "q", self.q, (None, len(names)), n=n)
        check_finite(f % "q", q)
        object.__setattr__(self, "joint_names", names)
        object.__setattr__(self, "timestamps", t)
        object.__setattr__(self, "q", q)
        if self.qd is not None:
            qd = as_array(f % "qd", self.qd, (None, len(names)), n=n)
            check_finite(f % "qd", qd)
            object.__setattr__(self, "qd", qd)
        if self.ee_poses is not None:
            ee = as_array(f % "ee_poses", self.ee_poses, (None, 4, 4), n=n)
            check_poses(f % "ee_poses", ee)
            object.__setattr__(self, "ee_poses", ee)
        if self.targets is not None:
            tg = as_array(f % "targets", self.targets, (None, 4, 4), n=n)
            has = np.isfinite(tg).all(axis=(1, 2))
            check_poses(f % "targets", tg, has)
            object.__setattr__(self, "targets", tg)
        for name in ("gripper", "pos_residual", "rot_residual"):
            val = getattr(self, name)
            default = np.full(n, np.nan) if name != "gripper" else None
            value = default if val is None else val
            if value is None:  # gripper stays None when not given
                continue
            arr = as_array(f % name, value, (None,), n=n)
            object.__setattr__(self, name, arr)
        if self.gripper is not None:
            check_finite(f % "gripper", self.gripper)
        for name, flag in (("converged", True), ("limit_violation", False), ("self_collision", False)):
            val = getattr(self, name)
            arr = as_array(f % name, np.full(n, flag) if val is None else val, (None,), bool, n=n)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "metadata", dict(self.metadata))
        object.__setattr__(self, "objects", _check_objects(f % "objects", self.objects, t))

    @property
    def num_frames(self) -> int:
        return len(self.timestamps)


def _check_objects(field: str, objects: Any, t: NDArray[np.float64]) -> tuple[ObjectTrack, ...]:
    """Objects as a tuple of ObjectTracks on the trajectory's clock, with unique names."""
    if isinstance(objects, ObjectTrack) or not isinstance(objects, (tuple, list)):
        raise ValidationError(field, "a tuple of ObjectTrack", type(objects).__name__)
    tracks = tuple(objects)
    for i, o in enumerate(tracks):
        if not isinstance(o, ObjectTrack):
            raise ValidationError(f"{field}[{i}]", "an ObjectTrack", type(o).__name__)
        if o.num_frames != len(t):
            raise ValidationError(f"{field}[{i}]({o.name}).timestamps", f"{len(t)} frames like q", str(o.num_frames))
        if not np.allclose(o.timestamps, t, rtol=0.0, atol=1e-9):
            worst = float(np.max(np.abs(o.timestamps - t)))
            raise ValidationError(
                f"{field}[{i}]({o.name}).timestamps", "the trajectory's timestamps", f"off by up to {worst:.3g} s"
            )
    names = [o.name for o in tracks]
    if len(set(names)) != len(names):
        raise ValidationError(field, "unique object names", repr(names))
    return tracks


def objects_on_clock(traj: RobotTrajectory, objects: Any) -> tuple[ObjectTrack, ...]:
    """``objects`` (tracks on the demo's clock) on ``traj``'s frames, stamped ``traj.timestamps``.

    A retimed trajectory (``metadata["source_time"]`` (T,) [s], the demo time each frame plays) gets every track
    resampled at those times (positions linear, rotations slerp: :func:`rwsdk.core.resample.resample_poses`);
    otherwise a track with the trajectory's frame count is re-stamped as it is, and one with another count is
    resampled at the trajectory's own timestamps.

    Raises:
        ValidationError: a source time outside a track's clock, or objects that are not ObjectTracks.
    """
    out = []
    src = traj.metadata.get("source_time")
    for i, o in enumerate(tuple(objects)):
        if not isinstance(o, ObjectTrack):
            raise ValidationError(f"objects_on_clock(objects)[{i}]", "an ObjectTrack", type(o).__name__)
        if src is None and o.num_frames == traj.num_frames:
            poses, valid = o.poses, o.valid
        else:
            at = traj.timestamps if src is None else src
            field = f"RobotTrajectory({traj.embodiment}).objects[{o.name}] times"
            s = check_source_time(field, at, traj.num_frames, o.timestamps)
            poses, valid = resample_poses(o.timestamps, o.poses, np.asarray(o.valid, bool), s)
        out.append(ObjectTrack(o.name, traj.timestamps, poses, valid, mesh=o.mesh, scale=o.scale, tags=o.tags, uid=o.uid))
    return tuple(out)


def with_objects(traj: RobotTrajectory, objects: Any) -> RobotTrajectory:
    """``traj`` carrying ``objects`` on its own clock (:func:`objects_on_clock`)."""
    return dataclasses.replace(traj, objects=objects_on_clock(traj, objects))
