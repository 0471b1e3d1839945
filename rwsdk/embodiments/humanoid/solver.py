"""Whole-body floating-base IK: one damped Gauss-Newton (Levenberg-Marquardt) solve per frame.

Tasks, stacked as weighted residuals with analytic Jacobians (compiled, :mod:`rwsdk.embodiments.humanoid.kernels`):

- point positions (K targets, world-aligned linear Jacobians),
- base and torso orientation (log3 error in the frame, inverse right Jacobian of SO(3) times the
  frame's angular Jacobian),
- contact feet: position and yaw of the foot frame held, roll and pitch pulled flat with the softer
  weight ``foot * flat`` (a leg without ankle roll cannot always put its sole flat),
- the floor: one-sided, a sole corner below z = 0 (a swing foot's: below ``ground_margin``, so the
  last iterate does not sink in) gives a residual, handled as an active set within each step,
- interaction (a carried object, :mod:`rwsdk.embodiments.humanoid.interaction`): a hand in contact pulled to its
  contact point on the object's surface, and the hand spheres, wrists and elbows kept out of every object's
  convex hull (one-sided rows), and a ``[hands]`` robot's fingertips pulled onto the surface while their hand is in
  contact (the finger joints free on those frames: the hand closes on the object in the body solve); absent without
  objects,
- posture (towards the standing posture) and smoothness (towards the previous frame: root position,
  root rotation log, joint angles).

Joint position limits intersected with the velocity window around the previous frame are enforced
on every step by clamping the violating joints to their bound and re-solving the rest (active-set
passes until no joint is added). Deterministic: no randomness, the previous frame is the warm start.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.humanoid.model import HumanoidModel
from rwsdk.embodiments.humanoid.spheres import SelfSpheres
from rwsdk.errors import ValidationError


@dataclass(frozen=True)
class FrameObjects:
    """The objects of one frame, in the world frame, as the interaction rows see them.

    Attributes:
        hand_targets: (2, 3) [m] where the left / right hand contact points go; hand_on: (2,) bool (in contact).
        rotations: (N, 3, 3), positions: (N, 3) [m] object poses; planes: (P, 4) convex-hull planes ``[n, d]`` in
        the objects' frames (inside: ``n . y < d``); ranges: (N, 2) each object's [start, stop) rows of ``planes``.
    """

    hand_targets: NDArray[np.float64]
    hand_on: NDArray[np.bool_]
    rotations: NDArray[np.float64]
    positions: NDArray[np.float64]
    planes: NDArray[np.float64]
    ranges: NDArray[np.int64]


@dataclass(frozen=True)
class FrameTargets:
    """Targets of one frame, in the world (canonical) frame.

    Attributes:
        points: (K, 3) [m] positions, one per body-map entry; weights: (K,) (0 = inactive).
        base_rot, torso_rot: (3, 3) rotation targets (None = no task).
        feet: two (4, 4) foot-frame poses or None per foot (None = the foot is not in contact).
        floor: [m] height of the floor (z); objects: the interaction targets (None: no object).
    """

    points: NDArray[np.float64]
    weights: NDArray[np.float64]
    base_rot: NDArray[np.float64] | None
    torso_rot: NDArray[np.float64] | None
    feet: tuple[NDArray[np.float64] | None, NDArray[np.float64] | None]
    floor: float = 0.0
    objects: FrameObjects | None = None


@dataclass(frozen=True)
class SolverWeights:
    """Task weights; ``ground_margin`` [m]; ``max_iters`` Gauss-Newton iterations per frame; LM lambda =
    ``damping + error_damping * |e|^2``; ``max_step``: largest step norm (trust region);
    ``velocity_limits``: the joint velocity window around the previous frame (False: position limits only);
    ``contact``: a hand in contact pulled to its point on the object; ``penetration``: one-sided, a checked point
    inside an object's hull; ``grip``: a fingertip of a hand in contact onto the object's surface (weak against the
    palm's ``contact``: the fingers close, the hand is not pulled off its point)."""

    base_rot: float = 2.0
    torso_rot: float = 1.0
    foot: float = 20.0
    ground: float = 500.0
    posture: float = 0.02
    smooth: float = 0.05
    flat: float = 0.2
    ground_margin: float = 0.005
    max_iters: int = 6
    damping: float = 1e-4
    error_damping: float = 1e-4
    max_step: float = 0.3
    tol: float = 1e-3
    self_collision: float = 5.0
    contact: float = 20.0
    penetration: float = 200.0
    grip: float = 2.0
    velocity_limits: bool = True


class WholeBodyIK:
    """Solves frames of one humanoid in sequence; ``solve(targets, q_prev, dt)`` -> (q (nq,), iterations).

    The numerical work runs in :mod:`rwsdk.embodiments.humanoid.kernels` (compiled once per machine and cached);
    this class converts Pinocchio configurations and :class:`FrameTargets` to the kernels' arrays.
    """

    def __init__(
        self,
        hm: HumanoidModel,
        weights: SolverWeights,
        spheres: SelfSpheres | None = None,
        arm_points: tuple[int, ...] = (),
        object_points: tuple[tuple, ...] = (),
    ):
        """``arm_points``: body-point indices kept out of objects with the hand spheres (the wrists and elbows);
        ``object_points``: more spheres kept out of objects, (Pinocchio frame id, offset [m] in it, radius [m]) each
        (the fingers of a ``[hands]`` robot), optionally with a 4th entry: the side (0 left, 1 right) whose contact
        pulls it onto the object's surface (a fingertip), -1 none."""
        from rwsdk.embodiments.humanoid.flat import WEIGHT_FIELDS, flatten

        self.hm, self.w = hm, weights
        extra = tuple((pt[0], pt[1]) for pt in object_points)
        self.flat = flatten(hm, spheres if weights.self_collision > 0 else None, extra)  # weight 0: no sphere frames
        self.nv = hm.model.nv
        self._W = np.array([float(getattr(weights, f)) for f in WEIGHT_FIELDS])
        hands = self.flat.hand_frames if len(self.flat.hand_frames) == 2 else np.zeros(2, np.int64)
        self._hand_f = np.ascontiguousarray(hands, np.int64)
        self._checks = np.array([*self.flat.hand_frames.tolist(), *arm_points, *self.flat.extra_frames.tolist()], np.int64)
        radii = [*hm.hand_radius[: len(self.flat.hand_frames)], *[0.0] * len(arm_points), *(pt[2] for pt in object_points)]
        self._check_r = np.array(radii, float)
        sides = [-1] * (len(self._checks) - len(object_points)) + [int(pt[3]) if len(pt) > 3 else -1 for pt in object_points]
        self._pull_side = np.array(sides, np.int64)
        self._no_pull = np.zeros(len(self._checks), np.bool_)
        pulls = self._pull_side >= 0  # the checks a hand's contact pulls onto the surface (None: none, g1)
        self._pulls, self._pull_hand = (pulls, np.maximum(self._pull_side, 0)) if pulls.any() else (None, None)
        self._no_objects = (np.zeros((2, 3)), np.zeros(2, np.bool_), np.zeros((0, 3, 3)), np.zeros((0, 3)),
                            np.zeros((0, 4)), np.zeros((0, 2), np.int64), self._hand_f, self._checks, self._check_r,
                            self._no_pull)  # fmt: skip

    def _inter(self, o: FrameObjects | None) -> tuple:
        if o is None:
            return self._no_objects
        if o.hand_on.any() and len(self.flat.hand_frames) != 2:
            raise ValidationError("FrameObjects.hand_on", "a model with hand contact frames (build_model adds them)", "none")
        return (
            np.ascontiguousarray(o.hand_targets, float), np.ascontiguousarray(o.hand_on, np.bool_),
            np.ascontiguousarray(o.rotations, float), np.ascontiguousarray(o.positions, float),
            np.ascontiguousarray(o.planes, float), np.ascontiguousarray(o.ranges, np.int64),
            self._hand_f, self._checks, self._check_r,
            self._no_pull if self._pulls is None else self._pulls & np.asarray(o.hand_on, np.bool_)[self._pull_hand],
        )  # fmt: skip

    def _args(self, t: FrameTargets) -> tuple:
        eye = np.eye(3)
        feet = np.stack([np.eye(4) if f is None else np.asarray(f, float) for f in t.feet])
        has_foot = np.array([f is not None for f in t.feet])
        return (
            self.flat.kin, self.flat.K, self.flat.C, np.ascontiguousarray(t.points, float), np.asarray(t.weights, float),
            eye if t.base_rot is None else np.ascontiguousarray(t.base_rot, float), t.base_rot is not None,
            eye if t.torso_rot is None else np.ascontiguousarray(t.torso_rot, float), t.torso_rot is not None,
            feet, has_foot, float(t.floor), self._inter(t.objects),
        )  # fmt: skip

    def stack(self, q: NDArray, t: FrameTargets) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        """Task residuals (m,), Jacobian (m, nv), sole-corner heights above the floor / margin (2 C,) and
        their rows (2 C, nv) at Pinocchio configuration ``q``, in the kernels' tangent (module docstring)."""
        from rwsdk.embodiments.humanoid.flat import to_state
        from rwsdk.embodiments.humanoid.kernels import stack

        return stack(*to_state(q), *self._args(t), self._W)

    def cost(self, q: NDArray, t: FrameTargets, q_ref: NDArray) -> float:
        """0.5 |weighted residual|^2 at ``q`` (floor barrier included) with smoothness towards ``q_ref``."""
        from rwsdk.embodiments.humanoid.flat import to_state
        from rwsdk.embodiments.humanoid.kernels import cost

        return float(cost(*to_state(q), *self._args(t), *to_state(q_ref), self.hm.q_home[7:], self._W))

    def foot_miss(self, q: NDArray, t: FrameTargets, foot_tol: float = 0.005) -> bool:
        """True when a locked foot is off its lock by more than ``foot_tol`` [m] or a sole corner is
        more than 1 mm below the floor (when the floor is a task: ``ground`` > 0)."""
        from rwsdk.embodiments.humanoid.flat import to_state
        from rwsdk.embodiments.humanoid.kernels import foot_miss

        a = self._args(t)
        floor = a[11] if self.w.ground > 0 else -np.inf  # no floor task: the floor is not a failure criterion
        return bool(foot_miss(*to_state(q), a[0], a[1], a[2], a[9], a[10], floor, foot_tol))

    def solve(
        self,
        t: FrameTargets,
        q_prev: NDArray[np.float64],
        dt: float | None,
        max_iters: int | None = None,
        q_ref: NDArray | None = None,
        bounds: tuple[NDArray, NDArray] | None = None,
    ) -> tuple[NDArray, int]:
        """Solve one frame from warm start ``q_prev`` (nq,); ``dt`` [s] sets the velocity window (None: none)
        around ``q_ref`` (default ``q_prev``: the previous frame), which is also the smoothness reference;
        ``bounds``: this frame's joint position bounds (J,) x 2 [rad] instead of the model's."""
        from rwsdk.embodiments.humanoid.flat import from_state, to_state
        from rwsdk.embodiments.humanoid.kernels import solve_frame

        hm = self.hm
        q_ref = q_prev if q_ref is None else q_ref
        lo, hi = (hm.lower, hm.upper) if bounds is None else bounds
        if dt is not None and self.w.velocity_limits:
            lo = np.maximum(lo, q_ref[7:] - hm.velocity * dt)
            hi = np.minimum(hi, q_ref[7:] + hm.velocity * dt)
        p, R, qj, iters = solve_frame(
            *to_state(q_prev), *self._args(t), *to_state(q_ref), hm.q_home[7:], lo, hi, self._W,
            int(max_iters or self.w.max_iters),
        )  # fmt: skip
        return from_state(p, R, qj), int(iters)
