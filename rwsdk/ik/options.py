"""The IK task vocabulary shared by every backend (IKOptions) and the self-checking result (IKResult)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from rwsdk.errors import IKCheckError, ValidationError

if TYPE_CHECKING:
    from rwsdk.kinematics.model import RobotModel


@dataclass(frozen=True)
class IKOptions:
    """Weights, tolerances and limits of a sequence IK problem (same meaning for every backend).

    Attributes:
        Weights multiply residuals (the pink / mink convention): the cost is
        (pos_weight * |e_pos|)^2 + (rot_weight * |e_rot|)^2 + (posture_weight * |q - posture|)^2 + ...
        pos_weight: weight of the TCP position error [1/m].
        rot_weight: weight of the TCP orientation error [1/rad].
        posture_weight: weight of the posture term (pull towards ``posture``). The built-in solver applies
            it only in the null space of the pose task (step gain w / (w + 1e-4) per frame), so it
            never biases a reachable pose; pink / mink / placo add it as a low-priority task.
        smooth_weight: weight of a damping term on the frame-to-frame joint change (pink / mink / placo
            damping task); the built-in solver's minimum-norm LM steps from the previous frame already
            give the smallest change, so it is only used there as an extra pull in the null space.
        pos_tol: a frame converged when its TCP position error is below this [m] ...
        rot_tol: ... and its orientation error (geodesic angle) below this [rad].
        max_iters: iterations per frame (and per restart).
        seeds: random restarts (uniform in the joint limits, from ``np.random.default_rng(seed)``) tried on
            any frame whose warm start fails (the first frame starts from q_init); the converged restart
            closest to the previous frame wins. When none converges, the warm-started best effort is kept
            (frame 0: the smallest residual). Deterministic for a given ``seed``.
        seed: the restart generator's seed.
        restart_interval: after a frame whose restarts all fail, the following failing frames skip restarts for
            this many frames unless their residual drops below a quarter of that frame's (bounds the cost of
            long unreachable stretches without missing the frame where the target becomes reachable again).
        dt: frame period [s]; when set, |q_t - q_{t-1}| <= velocity_limit * dt per joint. None = off.
        avoid_self_collision: check every frame for self-collision (coal); the built-in solver also
            re-solves colliding frames from restarts and keeps a collision-free solution when it finds one.
        posture: (n,) posture target; None = the first frame's solution (keeps the arm's configuration).
        max_collision_repairs: bound on the built-in solver's collision re-solves per sequence.
    """

    pos_weight: float = 1.0
    rot_weight: float = 0.3
    posture_weight: float = 1e-3
    smooth_weight: float = 0.0
    pos_tol: float = 1e-4
    rot_tol: float = 1e-3
    max_iters: int = 100
    seeds: int = 16
    seed: int = 0
    restart_interval: int = 10
    dt: float | None = None
    avoid_self_collision: bool = True
    posture: tuple[float, ...] | None = None
    max_collision_repairs: int = 20

    def __post_init__(self) -> None:
        for name in ("pos_weight", "rot_weight", "pos_tol", "rot_tol"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValidationError(f"IKOptions.{name}", "a positive finite number", repr(v))
        for name in ("posture_weight", "smooth_weight"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValidationError(f"IKOptions.{name}", "a non-negative finite number", repr(v))
        if self.max_iters < 1 or self.seeds < 0 or self.max_collision_repairs < 0 or self.restart_interval < 0:
            raise ValidationError(
                "IKOptions", "max_iters >= 1, seeds >= 0, max_collision_repairs >= 0, restart_interval >= 0", repr(self)
            )
        if self.dt is not None and not (np.isfinite(self.dt) and self.dt > 0):
            raise ValidationError("IKOptions.dt", "None or a positive frame period [s]", repr(self.dt))

    def restart_seeds(self, model: RobotModel) -> np.ndarray:
        """(seeds, n) deterministic restart configurations, uniform inside the joint limits (continuous joints: one turn)."""
        rng = np.random.default_rng(self.seed)
        return rng.uniform(*model.sampling_bounds(), size=(self.seeds, model.nq))


@dataclass(frozen=True)
class IKResult:
    """Per-frame output of a sequence IK solve.

    Attributes:
        q: (T, n) joint positions [rad or m] in ``model.joint_names`` order, always inside the limits.
        pos_err: (T,) TCP position error [m].
        rot_err: (T,) TCP orientation error, geodesic angle [rad].
        converged: (T,) bool, pos_err < pos_tol and rot_err < rot_tol.
        iterations: (T,) int, solver iterations spent on the frame (restarts included).
        backend: name of the backend that solved it.
        seconds: wall time of the whole solve_sequence call [s] (validation and collision checks included).
        self_collision: (T,) bool, the frame's configuration is in self-collision (all False when
            ``collision_checked`` is False).
        collision_checked: whether self-collision was checked (needs collision geometry and
            ``avoid_self_collision``).
    """

    q: np.ndarray
    pos_err: np.ndarray
    rot_err: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray
    backend: str
    seconds: float
    self_collision: np.ndarray
    collision_checked: bool
    model: RobotModel = field(repr=False)
    targets: np.ndarray = field(repr=False)
    options: IKOptions = field(repr=False)

    @property
    def ms_per_frame(self) -> float:
        return 1e3 * self.seconds / max(1, len(self.q))

    @property
    def limit_margin(self) -> np.ndarray:
        """(T,) smallest distance of any joint to its position limit [rad or m]; negative would be a violation."""
        return np.min(np.minimum(self.q - self.model.lower, self.model.upper - self.q), axis=1)

    def check(self, tol: float = 1e-6) -> IKResult:
        """Recompute the residuals with Pinocchio FK (independent of the solver) and check the flags.

        Raises:
            IKCheckError: a residual differs by more than ``tol``, a frame leaves the joint limits, or a
                converged flag disagrees with the tolerances.
        """
        from rwsdk.conventions import pose_errors

        pos, rot = pose_errors(self.model.fk_batch(self.q), self.targets)
        for name, mine, ref in (("pos_err", self.pos_err, pos), ("rot_err", self.rot_err, rot)):
            bad = np.flatnonzero(np.abs(mine - ref) > tol)
            if bad.size:
                raise IKCheckError(int(bad[0]), name, float(mine[bad[0]]), float(ref[bad[0]]))
        inside = self.model.within_limits(self.q)
        if not inside.all():
            t = int(np.flatnonzero(~inside)[0])
            raise IKCheckError(
                t, "limit margin", 0.0, float(np.min(np.minimum(self.q[t] - self.model.lower, self.model.upper - self.q[t])))
            )
        expect = (pos < self.options.pos_tol) & (rot < self.options.rot_tol)
        bad = np.flatnonzero(expect != self.converged)
        if bad.size:
            raise IKCheckError(int(bad[0]), "converged flag", float(self.converged[bad[0]]), float(expect[bad[0]]))
        return self

    def summary(self) -> dict[str, Any]:
        """Plain numbers for reports."""
        return {
            "backend": self.backend,
            "frames": len(self.q),
            "converged_frames": int(self.converged.sum()),
            "max_pos_err_m": float(self.pos_err.max(initial=0.0)),
            "max_rot_err_rad": float(self.rot_err.max(initial=0.0)),
            "self_collisions": int(self.self_collision.sum()),
            "min_limit_margin": float(self.limit_margin.min(initial=np.inf)),
            "ms_per_frame": self.ms_per_frame,
        }
