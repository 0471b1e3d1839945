"""A hand's kinematic tree in its palm frame, flattened into arrays for the jitted solver.

Built once from the Pinocchio model of the spec's model file: every joint must be revolute (1 DoF);
the palm frame must be fixed to the model root. Mimic joints are reduced away exactly:
``q_full = A @ q + b`` with ``q`` the independent (trajectory) joints.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.hand.spec import SideSpec
from rwsdk.errors import FileFormatError, FrameNotFoundError, JointNotFoundError, UnsupportedJointError

_AXES = {"RX": (1.0, 0.0, 0.0), "RY": (0.0, 1.0, 0.0), "RZ": (0.0, 0.0, 1.0)}


@dataclass(frozen=True)
class HandKinematics:
    """Flattened kinematics, all in the palm frame.

    Attributes:
        joint_names: (J,) every model joint, Pinocchio order (= columns of q_full).
        parents: (J,) parent joint index, -1 for joints hanging from the palm.
        placements: (J, 4, 4) joint placement in its parent joint frame (palm frame for roots), at q = 0.
        axes: (J, 3) unit rotation axis in the joint frame.
        ancestors: (J, J) bool, ``ancestors[j, a]``: joint a moves joint j (a == j included).
        point_joint: (P,) joint each spec point hangs from (-1: fixed in the palm).
        point_local: (P, 3) [m] the point in that joint's frame (palm frame when fixed).
        A, b: (J, n), (J,) the mimic reduction q_full = A q + b.
        lower, upper: (n,) [rad] limits of the independent joints (mimic ranges folded in).
        names: (n,) independent joint names (trajectory columns).
        model: the Pinocchio model (for independent checks), palm_frame its palm frame id.
    """

    joint_names: tuple[str, ...]
    parents: NDArray[np.int64]
    placements: NDArray[np.float64]
    axes: NDArray[np.float64]
    ancestors: NDArray[np.bool_]
    point_joint: NDArray[np.int64]
    point_local: NDArray[np.float64]
    A: NDArray[np.float64]
    b: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    names: tuple[str, ...]
    model: Any
    palm_frame: int

    @property
    def n(self) -> int:
        return len(self.names)

    def full(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """``q`` (..., n) independent -> (..., J) every model joint."""
        return q @ self.A.T + self.b


def _axis(joint: Any, name: str) -> NDArray[np.float64]:
    short = joint.shortname()
    if short.startswith("JointModelR") and short[-1] in "XYZ" and len(short) == len("JointModelRX"):
        return np.array(_AXES[short[-2:]])
    if short == "JointModelRevoluteUnaligned":
        a = np.asarray(joint.extract().axis, dtype=float)
        return a / np.linalg.norm(a)
    raise UnsupportedJointError(name, short, "rwsdk-hands handles revolute joints with end stops only")


def build_kinematics(side: SideSpec, path: object, pin_model: Any) -> HandKinematics:
    """Flatten ``pin_model`` (loaded from ``path``) for ``side``.

    Raises:
        FrameNotFoundError: the palm frame or a point frame is not in the model.
        JointNotFoundError: a mimic joint or driver is not in the model.
        UnsupportedJointError: a joint is not revolute.
        FileFormatError: the palm frame moves with a joint, or a joint has no finite limits.
    """

    m = pin_model
    frames = [f.name for f in m.frames]
    if not m.existFrame(side.palm_frame):
        raise FrameNotFoundError(side.palm_frame, frames, path)
    pf = m.getFrameId(side.palm_frame)
    if m.frames[pf].parentJoint != 0:
        raise FileFormatError(path, f"palm frame {side.palm_frame!r} must be fixed to the model root, it moves with a joint")
    palm_inv = m.frames[pf].placement.inverse()
    J = m.njoints - 1
    names = tuple(m.names[1:])
    parents = np.array([m.parents[j] - 1 for j in range(1, m.njoints)], dtype=np.int64)
    placements = np.zeros((J, 4, 4))
    axes = np.zeros((J, 3))
    for j in range(1, m.njoints):
        if m.joints[j].nq != 1 or m.idx_qs[j] != j - 1:
            raise UnsupportedJointError(
                names[j - 1], m.joints[j].shortname(), "one 1-DoF revolute joint per model joint expected"
            )
        axes[j - 1] = _axis(m.joints[j], names[j - 1])
        M = m.jointPlacements[j]
        placements[j - 1] = (palm_inv * M).homogeneous if parents[j - 1] < 0 else M.homogeneous
    ancestors = np.zeros((J, J), dtype=bool)
    for j in range(J):
        a = j
        while a >= 0:
            ancestors[j, a] = True
            a = parents[a]
    pj, pl = [], []
    for p in side.points:
        if not m.existFrame(p.frame):
            raise FrameNotFoundError(p.frame, frames, path)
        f = m.frames[m.getFrameId(p.frame)]
        local = f.placement.act(p.xyz)
        if f.parentJoint == 0:
            pj.append(-1)
            pl.append(palm_inv.act(local))
        else:
            pj.append(f.parentJoint - 1)
            pl.append(local)
    lo_full, hi_full = np.asarray(m.lowerPositionLimit, float), np.asarray(m.upperPositionLimit, float)
    if not (np.isfinite(lo_full).all() and np.isfinite(hi_full).all() and (hi_full > lo_full).all()):
        raise FileFormatError(path, "every hand joint needs finite limits lower < upper")
    A, b, lo, hi, ind = _reduce(side, names, lo_full, hi_full, path)
    return HandKinematics(
        names, parents, placements, axes, ancestors, np.array(pj, dtype=np.int64), np.array(pl), A, b, lo, hi, ind, m, pf
    )


def _reduce(side: SideSpec, names: tuple[str, ...], lo_full, hi_full, path: object):
    """Mimic reduction q_full = A q + b and the independent joints' limits (mimic ranges folded in)."""
    for mm in side.mimic:
        for jn in (mm.joint, mm.driver):
            if jn not in names:
                raise JointNotFoundError(jn, names, path)
    mimicked = {mm.joint: mm for mm in side.mimic}
    ind = tuple(n for n in names if n not in mimicked)
    col = {n: i for i, n in enumerate(ind)}
    A = np.zeros((len(names), len(ind)))
    b = np.zeros(len(names))
    lo, hi = np.array([lo_full[names.index(n)] for n in ind]), np.array([hi_full[names.index(n)] for n in ind])
    for r, n in enumerate(names):
        if n in mimicked:
            mm = mimicked[n]
            A[r, col[mm.driver]] = mm.multiplier
            b[r] = mm.offset
            if mm.multiplier == 0:
                continue
            bounds = sorted(((lo_full[r] - mm.offset) / mm.multiplier, (hi_full[r] - mm.offset) / mm.multiplier))
            c = col[mm.driver]
            lo[c], hi[c] = max(lo[c], bounds[0]), min(hi[c], bounds[1])
        else:
            A[r, col[n]] = 1.0
    if (lo > hi).any():
        raise FileFormatError(path, "mimic joint ranges leave a driver joint with an empty range")
    return A, b, lo, hi, ind


def load_kinematics(side: SideSpec) -> HandKinematics:
    """Load ``side``'s model file from its wheel (assembled / reduced as the spec says) and flatten it.

    Raises:
        MissingDependencyError: the wheel shipping the model is not installed.
        JointNotFoundError: a locked joint is not in the model.
    """
    import pinocchio as pin

    from rwsdk.embodiments.model_source import resolve

    sd = side
    path, _ = resolve(sd.model)
    if sd.assemble is not None:
        from rwsdk.embodiments.hand.mjcf_assemble import assemble

        path = assemble(path, sd.assemble)
    model = pin.buildModelFromUrdf(str(path)) if sd.model.format == "urdf" else pin.buildModelFromMJCF(str(path))
    if sd.locked:
        q_ref = pin.neutral(model)
        ids = []
        for name, value in sd.locked.items():
            if not model.existJointName(name):
                raise JointNotFoundError(name, list(model.names)[1:], path)
            jid = model.getJointId(name)
            q_ref[model.idx_qs[jid]] = value
            ids.append(jid)
        model = pin.buildReducedModel(model, ids, q_ref)
    return build_kinematics(sd, path, model)
