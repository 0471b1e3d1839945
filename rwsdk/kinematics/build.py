"""Assembling a reduced, controlled Pinocchio model from a loaded file (used by RobotModel.from_file).

Steps: pick the controlled joints (default: the 1-DoF joints on the chain root -> ee_frame), lock
every other joint at its ``locked`` value or neutral (``pin.buildReducedModel``), add a TCP frame
(``ee_frame @ tcp_offset``), read limits, and prepare self-collision pairs. A model whose link and joint
share a name is refused first with a FileFormatError naming them (Pinocchio cannot reduce it).

A URDF ``continuous`` joint is a Pinocchio revolute-unbounded joint (``RUBX`` / ``RUBY`` / ``RUBZ``,
nq = 2 (cos, sin), nv = 1). It is controlled (and locked) by its angle [rad] like a revolute joint,
with limits -inf / +inf: it has no end stops, so none are invented.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from rwsdk.errors import FrameNotFoundError, JointNotFoundError, KinematicsError, UnsupportedJointError
from rwsdk.kinematics.loading import LoadedModel, frame_name_clashes, name_clash_error

TCP_FRAME = "rwsdk_tcp"
UNBOUNDED_LIMIT = 2.0 * np.pi
"""Replacement [rad or m] for a missing / infinite position limit (continuous hinge in MJCF)."""


@dataclass(frozen=True)
class ReducedParts:
    pin_model: Any
    geometry: Any
    tcp_frame_id: int
    joint_names: tuple[str, ...]
    pin_index: np.ndarray
    continuous: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    velocity_limit: np.ndarray
    locked_values: dict[str, float]


def _one_dof(model: Any, jid: int) -> bool:
    return model.joints[jid].nq == 1 and model.joints[jid].nv == 1


def is_continuous(model: Any, jid: int) -> bool:
    """True for a revolute joint without end stops (Pinocchio ``RUB*`` / ``RevoluteUnbounded*``: q = (cos, sin))."""
    j = model.joints[jid]
    short = j.shortname()
    return j.nq == 2 and j.nv == 1 and ("RUB" in short or "RevoluteUnbounded" in short)


def _controllable(model: Any, jid: int) -> bool:
    """One angle or length per joint: 1-DoF joints and continuous revolute joints."""
    return _one_dof(model, jid) or is_continuous(model, jid)


def choose_joints(model: Any, ee_frame: str, joints: Sequence[str] | None, path: str) -> tuple[str, ...]:
    """The controlled joint names, validated (default: the 1-DoF and continuous joints on the root -> ee_frame chain)."""
    if not model.existFrame(ee_frame):
        raise FrameNotFoundError(ee_frame, [f.name for f in model.frames], path)
    parent = model.frames[model.getFrameId(ee_frame)].parentJoint
    names = list(model.names)
    if joints is None:
        chain = [int(j) for j in model.supports[parent] if j != 0]
        bad = [names[j] for j in chain if not _controllable(model, j)]
        if bad:
            j = names.index(bad[0])
            raise UnsupportedJointError(bad[0], model.joints[j].shortname(), "pass joints= to lock it or choose another model")
        return tuple(names[j] for j in chain)
    available = [names[j] for j in range(1, model.njoints) if _controllable(model, j)]
    for name in joints:
        if name not in names[1:]:
            raise JointNotFoundError(name, available, path)
        jid = names.index(name)
        if not _controllable(model, jid):
            raise UnsupportedJointError(name, model.joints[jid].shortname(), "only 1-DoF and continuous joints can be controlled")
    if len(set(joints)) != len(joints):
        raise KinematicsError(f"joints lists a joint twice: {list(joints)}")
    return tuple(joints)


def reduce_model(
    loaded: LoadedModel,
    ee_frame: str,
    joints: Sequence[str] | None,
    locked: Mapping[str, float] | None,
    tcp_offset: np.ndarray,
    velocity_limits: Mapping[str, float] | None,
    path: str,
) -> ReducedParts:
    """Reduce ``loaded`` to the controlled joints and add the TCP frame. See the module docstring."""
    import pinocchio as pin

    full = loaded.model
    clashes = frame_name_clashes(full)
    if clashes:
        raise name_clash_error(path, sorted(clashes))
    controlled = choose_joints(full, ee_frame, joints, path)
    names = list(full.names)
    locked = dict(locked or {})
    for name in locked:
        if name not in names[1:]:
            raise JointNotFoundError(name, names[1:], path)
        if name in controlled:
            raise KinematicsError(f"joint {name!r} is both controlled and locked")
    q_ref = pin.neutral(full)
    locked_values: dict[str, float] = {}
    lock_ids = []
    for jid in range(1, full.njoints):
        if names[jid] in controlled:
            continue
        lock_ids.append(jid)
        if _one_dof(full, jid):
            i = full.idx_qs[jid]
            lo, hi = full.lowerPositionLimit[i], full.upperPositionLimit[i]
            value = float(locked.get(names[jid], np.clip(q_ref[i], lo, hi) if lo <= hi else q_ref[i]))
            q_ref[i] = value
            locked_values[names[jid]] = value
        elif is_continuous(full, jid):
            i, angle = full.idx_qs[jid], float(locked.get(names[jid], 0.0))
            q_ref[i], q_ref[i + 1] = np.cos(angle), np.sin(angle)
            locked_values[names[jid]] = angle
        elif names[jid] in locked:
            raise UnsupportedJointError(
                names[jid], full.joints[jid].shortname(), "only 1-DoF and continuous joints can be locked at a value"
            )
    if loaded.geometry is not None:
        reduced, geometry = pin.buildReducedModel(full, loaded.geometry, lock_ids, q_ref)
    else:
        reduced, geometry = pin.buildReducedModel(full, lock_ids, q_ref), None
    ee_id = reduced.getFrameId(ee_frame)
    ee = reduced.frames[ee_id]
    tcp_id = reduced.addFrame(
        pin.Frame(TCP_FRAME, ee.parentJoint, ee_id, ee.placement * pin.SE3(tcp_offset), pin.FrameType.OP_FRAME)
    )
    jids = [reduced.getJointId(n) for n in controlled]
    pin_index = np.array([reduced.idx_qs[j] for j in jids], dtype=np.int64)
    continuous = np.array([is_continuous(reduced, j) for j in jids], dtype=bool)
    lower = np.array(reduced.lowerPositionLimit[pin_index], dtype=float)
    upper = np.array(reduced.upperPositionLimit[pin_index], dtype=float)
    lower[continuous], upper[continuous] = -np.inf, np.inf
    unbounded = ~continuous & (
        ~np.isfinite(lower) | ~np.isfinite(upper) | (np.abs(lower) > 1e6) | (np.abs(upper) > 1e6) | (lower >= upper)
    )
    if unbounded.any():
        warnings.warn(
            f"{path}: joints {[controlled[i] for i in np.flatnonzero(unbounded)]} have no finite position limits; "
            f"using [-{UNBOUNDED_LIMIT:.4f}, {UNBOUNDED_LIMIT:.4f}]",
            UserWarning,
            stacklevel=3,
        )
        lower[unbounded], upper[unbounded] = -UNBOUNDED_LIMIT, UNBOUNDED_LIMIT
        reduced.lowerPositionLimit[pin_index[unbounded]] = lower[unbounded]
        reduced.upperPositionLimit[pin_index[unbounded]] = upper[unbounded]
    vel = np.array(reduced.velocityLimit[[reduced.idx_vs[j] for j in jids]], dtype=float)
    vel[~np.isfinite(vel) | (vel <= 0)] = np.inf
    for name, value in (velocity_limits or {}).items():
        if name not in controlled:
            raise JointNotFoundError(name, controlled, path)
        if not (np.isfinite(value) and value > 0):
            raise KinematicsError(f"velocity limit of {name!r} must be a positive finite number, got {value}")
        vel[controlled.index(name)] = float(value)
    return ReducedParts(reduced, geometry, int(tcp_id), controlled, pin_index, continuous, lower, upper, vel, locked_values)
