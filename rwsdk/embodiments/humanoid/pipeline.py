"""Sequence retargeting: canonical human keypoints (T, K, 3) -> floating-base configurations (T, nq).

Steps: floor estimate, limb-length scaling, foot contacts from the human, target assembly, then the
whole-body IK frame by frame, warm-started from the previous frame (the first frame starts from the
standing posture under the pelvis target and gets more iterations). With objects, their interaction with the
hands (:mod:`rwsdk.embodiments.humanoid.objects`) is built from the human before the solve: a hand in contact has
its contact point as a target instead of its wrist point, and the arms are kept out of the objects. A foot that touches down is
locked flat where it is at that moment (its xy and yaw), for the whole contact phase; a phase that
starts on the first frame is locked at the phase's mean scaled ankle (see :mod:`rwsdk.embodiments.humanoid.targets`).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.humanoid.contacts import detect_contacts
from rwsdk.embodiments.humanoid.model import HumanoidModel, frame_positions
from rwsdk.embodiments.humanoid.objects import build_interactions, sequence_objects
from rwsdk.embodiments.humanoid.solver import FrameTargets, SolverWeights, WholeBodyIK
from rwsdk.embodiments.humanoid.spec import HumanoidSpec
from rwsdk.embodiments.humanoid.spheres import SelfSpheres
from rwsdk.embodiments.humanoid.targets import SequenceTargets, body_rotations, foot_locks


@dataclass(frozen=True)
class SequenceResult:
    """qs: (T, nq) configurations; targets: the targets solved for; seconds: IK wall time; iterations: total."""

    qs: NDArray[np.float64]
    targets: SequenceTargets
    scales: dict[str, float]
    seconds: float
    iterations: int
    interactions: tuple = ()


def human_floor(keypoints: NDArray[np.float64], names: tuple[str, ...]) -> float:
    """[m] floor height of the human data: 2nd percentile of the lowest foot joint per frame."""
    feet = [names.index(n) for n in ("left_ankle", "left_toe", "right_ankle", "right_toe")]
    return float(np.percentile(keypoints[:, feet, 2].min(axis=1), 2))


def build_targets(
    spec: HumanoidSpec, hm: HumanoidModel, human: NDArray, timestamps: NDArray, foot_contacts: bool = True,
    **contact_options: float,
):  # fmt: skip
    """SequenceTargets and scale factors from canonical human keypoints (T, K, 3) in ``spec.body_map`` order;
    ``foot_contacts=False``: no contact detected (the feet follow the human feet, nothing is locked)."""
    from rwsdk.embodiments.humanoid.scaling import scale_keypoints

    names = tuple(p.human for p in spec.body_map)
    robot_pts = frame_positions(hm, hm.q_home, hm.point_ids)
    robot_floor = float(frame_positions(hm, hm.q_home, hm.corner_ids)[:, 2].min())
    floor = human_floor(human, names)
    base_rot, _ = body_rotations(human, names)
    pts, scales = scale_keypoints(human, robot_pts, names, tuple(p.parent for p in spec.body_map), floor, robot_floor, base_rot)
    pts[..., 2] += floor  # back in the canonical frame: the human's floor is the robot's floor
    base_rot, torso_rot = body_rotations(pts, names)
    contact = np.stack(
        [detect_contacts(human[:, names.index(f"{s}_ankle")], human[:, names.index(f"{s}_toe")], timestamps, **contact_options)
         for s in ("left", "right")]
    )  # fmt: skip
    if not foot_contacts:
        contact[:] = False
    locks = np.stack(
        [foot_locks(pts[:, names.index(f"{f.side}_ankle")], pts[:, names.index(f"{f.side}_toe")], contact[i], f,
                    spec.point(f"{f.side}_ankle").offset if spec.point(f"{f.side}_ankle").link == f.frame else np.zeros(3), floor)
         for i, f in enumerate(spec.feet)]
    )  # fmt: skip
    return SequenceTargets(pts, base_rot, torso_rot, contact, locks, floor), scales


def _touchdown(hm: HumanoidModel, spec: HumanoidSpec, q: NDArray, side: int, floor: float = 0.0) -> NDArray[np.float64]:
    """(4, 4) flat lock of foot ``side`` under its pose at ``q``: same xy and yaw, sole on the floor."""
    import pinocchio as pin

    pin.framesForwardKinematics(hm.model, hm.data, q)
    M = hm.data.oMf[hm.foot_ids[side]]
    yaw = float(np.arctan2(M.rotation[1, 0], M.rotation[0, 0]))
    c, s = np.cos(yaw), np.sin(yaw)
    T = np.eye(4)
    T[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    T[:2, 3] = M.translation[:2]
    T[2, 3] = floor - float(spec.feet[side].corners[:, 2].mean())
    return T


def _placed_home(hm: HumanoidModel, pelvis: NDArray, base_rot: NDArray | None) -> NDArray[np.float64]:
    """The standing posture with the base at ``pelvis`` (3,) [m], rotated by ``base_rot`` (3, 3)."""
    from scipy.spatial.transform import Rotation

    from rwsdk.embodiments.humanoid.model import base_offset

    q = hm.q_home.copy()
    R = np.eye(3) if base_rot is None else base_rot
    off = base_offset(hm)
    R_root = R @ off[:3, :3].T
    q[:3] = pelvis - R_root @ off[:3, 3]  # the base frame (not the root joint) lands on the pelvis target
    q[3:7] = Rotation.from_matrix(R_root).as_quat()  # (x, y, z, w): Pinocchio's order
    return q


def _initial(hm: HumanoidModel, t: SequenceTargets) -> NDArray[np.float64]:
    return _placed_home(hm, t.points[0, 0], t.base_rot[0])


def solve_sequence(
    spec: HumanoidSpec,
    hm: HumanoidModel,
    human: NDArray,
    timestamps: NDArray,
    weights: SolverWeights,
    spheres: SelfSpheres | None = None,
    objects: tuple = (),
    body: Any = None,
    interaction_options: dict[str, Any] | None = None,
    object_points: tuple = (),
    free_joints: tuple = (),
    **contact_options: Any,
) -> SequenceResult:
    """Retarget the whole sequence; ``human`` (T, K, 3) [m] canonical keypoints in ``spec.body_map`` order;
    ``spheres``: self-collision proxies kept apart by the IK (None: self-collision not avoided); ``objects``: the
    demo's object tracks, with ``body`` its BodyTrack (finger joints) and ``interaction_options`` the keyword
    arguments of :func:`rwsdk.embodiments.humanoid.objects.build_interactions`; ``object_points``: more spheres kept
    out of the objects (:class:`rwsdk.embodiments.humanoid.solver.WholeBodyIK`); ``free_joints``: see
    :func:`solve_targets`."""
    targets, scales = build_targets(spec, hm, human, timestamps, **contact_options)
    w = np.tile([p.weight for p in spec.body_map], (len(timestamps), 1))
    interactions: tuple = ()
    if objects and body is not None:
        names = [p.human for p in spec.body_map]
        wrists = [names.index(f"{s}_wrist") for s in ("left", "right")]
        opts = {"object_scale": spec.object_scale, **(interaction_options or {})}
        interactions = build_interactions(
            tuple(objects), body, human[:, wrists], targets.points[:, wrists], targets.floor, scales["leg"], **opts
        )
    return solve_targets(spec, hm, targets, w, timestamps, weights, scales, spheres=spheres, interactions=interactions,
                         object_points=object_points if interactions else (),
                         free_joints=free_joints if interactions else ())  # fmt: skip


def _free_bounds(
    hm: HumanoidModel, free_joints: tuple, hand_on: NDArray, q_prev: NDArray, dt: float | None
) -> tuple[NDArray, NDArray]:
    """Joint bounds (J,) x 2 of one frame: a hand in contact has its ``free_joints`` bounds, one out of contact its
    standing posture, reached from ``q_prev`` within the velocity limits."""
    lo, hi = hm.lower.copy(), hm.upper.copy()
    for side, cols, lower, upper in free_joints:
        if hand_on[side]:
            lo[cols], hi[cols] = lower, upper
        else:
            home = hm.q_home[7:][cols]
            if dt is not None:
                v = hm.velocity[cols] * dt
                home = np.clip(home, q_prev[7:][cols] - v, q_prev[7:][cols] + v)
            lo[cols] = hi[cols] = home
    return lo, hi


def solve_targets(
    spec: HumanoidSpec,
    hm: HumanoidModel,
    targets: SequenceTargets,
    point_weights: NDArray,
    timestamps: NDArray,
    weights: SolverWeights,
    scales: dict[str, float],
    use_torso: bool = True,
    spheres: SelfSpheres | None = None,
    interactions: tuple = (),
    object_points: tuple = (),
    free_joints: tuple = (),
) -> SequenceResult:
    """Solve prepared targets frame by frame; ``point_weights`` (T, K) per-frame position-task weights;
    ``interactions``: :class:`rwsdk.embodiments.humanoid.interaction.ObjectInteraction` of the demo's objects;
    ``free_joints``: ``(side, columns (J,), lower (J,), upper (J,))`` [rad] per hand: joints ``hm`` holds at its
    standing posture that move within these bounds on the frames that hand is in contact (the fingers close in the
    solve) and go back to the standing posture within their velocity limits after it."""  # fmt: skip
    names = tuple(p.human for p in spec.body_map)
    arm = tuple(i for i, n in enumerate(names) if n in ("left_wrist", "right_wrist", "left_elbow", "right_elbow"))
    ik = WholeBodyIK(hm, weights, spheres, arm, object_points)
    per_frame = sequence_objects(interactions, np.asarray(hm.hand_radius, float)) if interactions else None
    wrist = [names.index(f"{s}_wrist") if f"{s}_wrist" in names else -1 for s in ("left", "right")]
    foot_pts = {i for i, n in enumerate(names) if n.endswith(("_ankle", "_toe"))}
    n = len(timestamps)
    qs = np.empty((n, hm.model.nq))
    locks = targets.foot_poses.copy()
    q = _initial(hm, targets)
    warm = FrameTargets(targets.points[0], point_weights[0], None, None, (None, None), targets.floor)
    ik.solve(warm, q, None, 1)
    ik.foot_miss(q, warm)
    ik.cost(q, warm, q)
    total = 0  # (those calls compiled or loaded the kernels: not part of the timed loop)
    start = time.perf_counter()
    for t in range(n):
        wt = point_weights[t].copy()
        for side_i, side in enumerate(("left", "right")):
            if targets.contact[side_i, t]:  # the locked pose replaces the foot's point targets
                wt[[i for i in foot_pts if names[i].startswith(side)]] = 0.0
                if t > 0 and not targets.contact[side_i, t - 1]:  # touch-down: lock where the foot is
                    locks[side_i, t:] = np.where(
                        np.isnan(locks[side_i, t:]), np.nan, _touchdown(hm, spec, q, side_i, targets.floor)
                    )
        fo = None if per_frame is None else per_frame[t]
        if fo is not None:
            for s in (0, 1):
                if fo.hand_on[s] and wrist[s] >= 0:  # the contact point replaces the hand's wrist target
                    wt[wrist[s]] = 0.0
        ft = FrameTargets(
            targets.points[t], wt, targets.base_rot[t], targets.torso_rot[t] if use_torso else None,
            tuple(locks[s, t] if targets.contact[s, t] else None for s in (0, 1)), targets.floor, fo,  # type: ignore[arg-type]
        )  # fmt: skip
        dt = None if t == 0 else float(timestamps[t] - timestamps[t - 1])
        q_prev = q
        bounds = None if fo is None or not free_joints else _free_bounds(hm, free_joints, fo.hand_on, q_prev, dt)
        q, it = ik.solve(ft, q_prev, dt, max_iters=60 if t == 0 else None, bounds=bounds)
        if ik.foot_miss(q, ft):  # not converged in the usual iterations: more, then a fresh start
            q, more = ik.solve(ft, q, dt, max_iters=40, q_ref=q_prev, bounds=bounds)
            it += more
            if ik.foot_miss(q, ft):
                fresh = _placed_home(hm, ft.points[0], ft.base_rot)
                q2, more = ik.solve(ft, fresh, None, max_iters=60, q_ref=q_prev, bounds=bounds)
                it += more
                if ik.cost(q2, ft, q_prev) < ik.cost(q, ft, q_prev):
                    q = q2
        qs[t] = q
        total += it
    targets = dataclasses.replace(targets, foot_poses=locks)
    return SequenceResult(qs, targets, scales, time.perf_counter() - start, total, tuple(interactions))
