"""The objects a humanoid trajectory carries: the demo's object tracks retargeted with the body.

:func:`build_interactions` runs before the solve: per object with a mesh, the human hands' contacts, the held
contact points and the object's poses in the robot's world under the scale policy
(:mod:`rwsdk.embodiments.humanoid.interaction`); :func:`sequence_objects` turns them into the solver's per-frame
:class:`rwsdk.embodiments.humanoid.solver.FrameObjects`. :func:`object_tracks_for` is the one place the
trajectory's ``objects`` are made: the retargeted poses (an object without a mesh is placed like an
untouched one: horizontal position scaled by the leg scale, height kept).
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.core.object import ObjectTrack
from rwsdk.core.trajectory import RobotTrajectory, objects_on_clock
from rwsdk.embodiments.humanoid.interaction import (
    SIDES,
    ObjectGeometry,
    ObjectInteraction,
    finger_joints,
    hand_contacts,
    locked_points,
    palm_joints,
    place_object,
)
from rwsdk.embodiments.humanoid.solver import FrameObjects
from rwsdk.errors import ValidationError

INTERACTION_OPTIONS = ("object_scale", "contact_on", "contact_off", "contact_min_frames", "interaction")


def _hand_joints(body: Any, side: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The hand's joints (T, H, 3) (wrist + SMPL-H fingers present) and its palm point (T, 3)."""
    from rwsdk.body_joints import match_joints

    names = tuple(body.joint_names)
    wrist = match_joints(names, (f"{side}_wrist",))[f"{side}_wrist"]
    fingers = [names.index(n) for n in finger_joints(side) if n in names]
    joints = body.positions[:, [wrist, *fingers]].astype(float)
    palm_idx = [names.index(n) for n in palm_joints(side)[1:] if n in names]
    palm = body.positions[:, [wrist, *palm_idx]].mean(axis=1) if len(palm_idx) == 4 else joints[:, 0]
    return joints, palm


def build_interactions(
    objects: tuple[ObjectTrack, ...],
    body: Any,
    human_wrists: NDArray[np.float64],
    robot_wrists: NDArray[np.float64],
    floor: float,
    leg_scale: float,
    *,
    object_scale: str = "keep",
    contact_on: float = 0.03,
    contact_off: float = 0.05,
    contact_min_frames: int = 5,
) -> tuple[ObjectInteraction, ...]:
    """One :class:`ObjectInteraction` per object (canonical frame, the body's clock).

    Args:
        objects: the demo's object tracks; body: its :class:`rwsdk.BodyTrack`;
        human_wrists, robot_wrists: (T, 2, 3) [m] the human wrists and the robot's scaled wrist targets (left, right);
        floor: [m]; leg_scale: the body's leg scale; object_scale: ``"keep"`` or ``"robot"``;
        contact_on, contact_off: [m] contact enter / leave distances; contact_min_frames: shortest contact run.

    Raises:
        ValidationError: an unknown ``object_scale``, or an object track not on the body's frames.
    """
    if object_scale not in ("keep", "robot"):
        raise ValidationError("object_scale", "'keep' or 'robot'", repr(object_scale))
    T = len(body.timestamps)
    hands = [_hand_joints(body, s) for s in SIDES]
    out = []
    for obj in objects:
        if obj.num_frames != T or np.abs(obj.timestamps - body.timestamps).max() > 1e-6:
            raise ValidationError(
                f"demo.objects[{obj.name}].timestamps", f"the body's {T} frames", f"{obj.num_frames} other frames"
            )
        poses = np.where(np.asarray(obj.valid, bool)[:, None, None], obj.poses, np.nan)
        if not np.isfinite(poses).all():
            poses = _fill_invalid(poses)
        scale = leg_scale if object_scale == "robot" else 1.0
        if obj.mesh is None:
            warnings.warn(f"object {obj.name!r} has no mesh: no hand contact is kept with it", UserWarning, stacklevel=3)
            none = np.zeros((2, T), bool)
            placed = place_object(poses, human_wrists, robot_wrists, none, floor, 1.0, leg_scale)
            nan3 = np.full((2, T, 3), np.nan)
            far = np.full((2, T), np.inf)
            out.append(ObjectInteraction(obj.name, 1.0, None, placed, poses, none, nan3, nan3.copy(), far))  # type: ignore[arg-type]
            continue
        mesh = obj.load_mesh()
        geom = ObjectGeometry.of(mesh)
        masks, dists, pts, nrm = [], [], [], []
        for joints, palm in hands:
            m, d = hand_contacts(joints, poses, geom, on=contact_on, off=contact_off, min_frames=contact_min_frames)
            p, n = locked_points(palm, poses, m, geom)
            masks.append(m), dists.append(d), pts.append(p), nrm.append(n)
        contact = np.array(masks)
        if scale != 1.0:
            mesh = mesh.copy()
            mesh.apply_scale(scale)
            geom = ObjectGeometry.of(mesh)
        placed = place_object(poses, human_wrists, robot_wrists, contact, floor, scale, leg_scale)
        out.append(ObjectInteraction(obj.name, scale, geom, placed, poses, contact, scale * np.array(pts), np.array(nrm),
                                     np.array(dists)))  # fmt: skip
    return tuple(out)


def _fill_invalid(poses: NDArray[np.float64]) -> NDArray[np.float64]:
    """Invalid (NaN) frames take the nearest valid frame's pose (held); all invalid: refused."""
    ok = np.isfinite(poses).all(axis=(1, 2))
    if not ok.any():
        raise ValidationError("object poses", "at least one valid frame", "none")
    idx = np.flatnonzero(ok)
    near = idx[np.abs(np.arange(len(poses))[:, None] - idx[None]).argmin(axis=1)]
    return poses[near]


def sequence_objects(interactions: tuple[ObjectInteraction, ...], hand_radius: NDArray[np.float64]) -> list[FrameObjects] | None:
    """Per frame the solver's :class:`FrameObjects` (None without an object with a mesh). A hand touching two objects
    on one frame goes to the first one's point."""
    used = [o for o in interactions if o.geometry is not None]
    if not used:
        return None
    T = len(used[0].poses)
    targets = np.zeros((2, T, 3))
    on = np.zeros((2, T), bool)
    for o in reversed(used):  # the first object wins
        tg = o.hand_targets(hand_radius)
        targets[o.contact] = tg[o.contact]
        on |= o.contact
    planes = np.concatenate([o.geometry.planes for o in used])
    sizes = np.cumsum([0, *(len(o.geometry.planes) for o in used)])
    ranges = np.stack([sizes[:-1], sizes[1:]], axis=1).astype(np.int64)
    R = np.stack([o.poses[:, :3, :3] for o in used], axis=1)  # (T, N, 3, 3)
    p = np.stack([o.poses[:, :3, 3] for o in used], axis=1)
    targets, on = np.ascontiguousarray(targets.transpose(1, 0, 2)), np.ascontiguousarray(on.T)  # per frame: contiguous rows
    return [FrameObjects(targets[t], on[t], R[t], p[t], planes, ranges) for t in range(T)]


def object_tracks_for(
    demo: Any, traj: RobotTrajectory, interactions: tuple[ObjectInteraction, ...] | None = None
) -> tuple[ObjectTrack, ...]:
    """The demo's objects on ``traj``'s frames in the robot's world: the retargeted poses of ``interactions`` (by
    name; the solve's), else placed like an untouched object (horizontal position x leg scale, height kept).

    Args:
        demo: the canonical :class:`rwsdk.HOIDemo` the trajectory was retargeted from.
        traj: the humanoid's trajectory (its world frame = the canonical frame).
    """
    by_name = {o.name: o for o in interactions or ()}
    leg = float(traj.metadata.get("scales", {}).get("leg", 1.0))
    out = []
    for o in objects_on_clock(traj, demo.objects):
        it = by_name.get(o.name)
        if it is not None and len(it.poses) == o.num_frames:
            poses, scale = it.poses, o.scale * it.scale
        else:
            poses, scale = o.poses.copy(), o.scale
            poses[:, :2, 3] *= leg
        out.append(ObjectTrack(o.name, o.timestamps, poses, o.valid, mesh=o.mesh, scale=scale, tags=o.tags, uid=o.uid))
    return tuple(out)
