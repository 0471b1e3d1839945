"""A humanoid's Pinocchio model flattened into the arrays the compiled solver (:mod:`rwsdk.embodiments.humanoid.kernels`) reads.

Built once per model: the actuated joints (1-DoF revolute, Pinocchio order) with their parent, fixed
placement and axis, the ancestor table, and the frames the solver uses (body points, sole corners,
feet, base, torso) as (joint, placement) pairs. Conversions between Pinocchio configurations (nq,) =
[root xyz, root quaternion (x, y, z, w), joints] and the solver state (p, R, q) live here too.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.humanoid.model import HumanoidModel
from rwsdk.errors import UnsupportedJointError
from rwsdk.kinematics.rotation_kernels import matrix_to_quat_xyzw, quat_xyzw_to_matrix

if TYPE_CHECKING:  # only the annotation: spheres.py builds spheres with flatten (a runtime import would loop)
    from rwsdk.embodiments.humanoid.spheres import SelfSpheres

WEIGHT_FIELDS = ("base_rot", "torso_rot", "foot", "ground", "posture", "smooth", "flat", "ground_margin",
                 "damping", "error_damping", "max_step", "tol", "self_collision", "contact", "penetration", "grip")  # fmt: skip
_AXES = {"RX": (1.0, 0.0, 0.0), "RY": (0.0, 1.0, 0.0), "RZ": (0.0, 0.0, 1.0)}


@dataclass(frozen=True)
class FlatHumanoid:
    """Arrays of one humanoid (J actuated joints, F = K + 2 C + 4 frames).

    Attributes:
        kin: (parents (J,), joint placements (J, 4, 4) in the parent joint frame (the root body's for
            -1), axes (J, 3), ancestors (J, J) bool, frame joint (F,),
            frame rotations (F, 3, 3), frame translations (F, 3) in that joint's frame, self-collision
            sphere pairs (P, 2) as frame indices and the distances they keep (P,) [m], then the broad
            phase: geometry bounding-sphere pairs (Q, 2) as frame indices, their distances (Q,) [m]
            and each one's [start, stop) range of sphere pairs (Q, 2)): the tuple every kernel takes.
        K: body points; C: corners per sole.
        hand_frames: (2,) frame indices of the left / right hand contact points (after the spheres).
        extra_frames: frame indices of the ``extra`` points (the last frames).
    """

    kin: tuple[NDArray, ...]
    K: int
    C: int
    hand_frames: NDArray[np.int64]
    extra_frames: NDArray[np.int64]


def _axis(joint, name: str) -> NDArray[np.float64]:
    short = joint.shortname()
    if short.startswith("JointModelR") and len(short) == len("JointModelRX") and short[-1] in "XYZ":
        return np.array(_AXES[short[-2:]])
    if short == "JointModelRevoluteUnaligned":
        a = np.asarray(joint.extract().axis, dtype=float)
        return a / np.linalg.norm(a)
    raise UnsupportedJointError(name, short, "the humanoid solver handles 1-DoF revolute joints")


def flatten(
    hm: HumanoidModel, spheres: SelfSpheres | None = None, extra: tuple[tuple[int, NDArray[np.float64]], ...] = ()
) -> FlatHumanoid:
    """Flatten ``hm``: joints 2.. of its Pinocchio model (joint 1 is the free-flyer root), plus the
    self-collision ``spheres`` as frames after the torso (none: no self-collision rows), the hand contact points and
    the ``extra`` points ((Pinocchio frame id, offset [m] in that frame) each; positions only) last."""
    m = hm.model
    J = m.njoints - 2
    parents = np.array([m.parents[j] - 2 for j in range(2, m.njoints)], dtype=np.int64)
    placements = np.array([m.jointPlacements[j].homogeneous for j in range(2, m.njoints)]).reshape(J, 4, 4)
    axes = np.array([_axis(m.joints[j], m.names[j]) for j in range(2, m.njoints)]).reshape(J, 3)
    anc = np.zeros((J, J), dtype=np.bool_)
    for j in range(J):
        a = j
        while a >= 0:
            anc[j, a] = True
            a = parents[a]
    frames = [*hm.point_ids, *np.ravel(hm.corner_ids).tolist(), *hm.foot_ids, hm.base_id, hm.torso_id]
    fjoint = [m.frames[int(f)].parentJoint - 2 for f in frames]
    frot = [m.frames[int(f)].placement.rotation for f in frames]
    ftrans = [m.frames[int(f)].placement.translation for f in frames]
    pairs, pair_d = np.zeros((0, 2), np.int64), np.zeros(0)
    gpairs, gpair_d, granges = np.zeros((0, 2), np.int64), np.zeros(0), np.zeros((0, 2), np.int64)
    if spheres is not None:
        base = len(frames)
        fjoint += [int(j) - 2 for j in spheres.joint]
        frot += [np.eye(3)] * len(spheres.joint)
        ftrans += list(spheres.center)
        pairs = spheres.pairs + base
        pair_d = spheres.distances()
        g_joint, g_centre, g_radius, g_pairs, granges = spheres.groups()
        gbase = len(fjoint)
        fjoint += [int(j) - 2 for j in g_joint]
        frot += [np.eye(3)] * len(g_joint)
        ftrans += list(g_centre)
        gpairs = g_pairs + gbase
        gpair_d = g_radius[g_pairs].sum(axis=1) - spheres.allowance
    hand_frames = np.arange(len(fjoint), len(fjoint) + len(hm.hand_ids), dtype=np.int64)
    fjoint += [m.frames[int(f)].parentJoint - 2 for f in hm.hand_ids]  # last: no index above moves
    frot += [m.frames[int(f)].placement.rotation for f in hm.hand_ids]
    ftrans += [m.frames[int(f)].placement.translation for f in hm.hand_ids]
    extra_frames = np.arange(len(fjoint), len(fjoint) + len(extra), dtype=np.int64)
    for f, offset in extra:
        M = m.frames[int(f)].placement
        fjoint.append(m.frames[int(f)].parentJoint - 2)
        frot.append(np.eye(3))
        ftrans.append(M.translation + M.rotation @ np.asarray(offset, float))
    kin = tuple(
        np.ascontiguousarray(a)
        for a in (parents, placements, axes, anc, np.array(fjoint, np.int64), np.array(frot), np.array(ftrans),
                  np.asarray(pairs, np.int64).reshape(-1, 2), np.asarray(pair_d, float),
                  np.asarray(gpairs, np.int64).reshape(-1, 2), np.asarray(gpair_d, float),
                  np.asarray(granges, np.int64).reshape(-1, 2))
    )  # fmt: skip
    return FlatHumanoid(kin, len(hm.point_ids), hm.corner_ids.shape[1], hand_frames, extra_frames)


def to_state(q: NDArray[np.float64]) -> tuple[NDArray, NDArray, NDArray]:
    """Pinocchio configuration (nq,) -> (root position (3,), root rotation (3, 3), joints (J,))."""
    return q[:3].copy(), quat_xyzw_to_matrix(q[3], q[4], q[5], q[6]), q[7:].copy()


def from_state(p: NDArray, R: NDArray, qj: NDArray) -> NDArray[np.float64]:
    """(root position, root rotation, joints) -> Pinocchio configuration (nq,)."""
    return np.concatenate([p, matrix_to_quat_xyzw(R), qj])
