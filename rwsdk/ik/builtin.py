"""The built-in backend: the whole warm-started sequence in one numba call (see builtin_kernels), then a
self-collision pass that re-solves colliding frames from restarts and re-runs the rest of the sequence
from the repaired frame.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from rwsdk.ik.backends import BackendInfo, BackendOutput

if TYPE_CHECKING:
    from rwsdk.ik.options import IKOptions
    from rwsdk.kinematics.model import RobotModel

INFO = BackendInfo(
    name="builtin",
    requires=("numba", "pinocchio"),
    formats=("urdf", "mjcf"),
    velocity_limits=True,
    collision_avoidance=True,
    description="box-bounded Levenberg-Marquardt on a numba-compiled chain, null-space posture, restarts",
)


def unsupported(model: RobotModel) -> str | None:
    """The built-in solver handles every RobotModel (its chain is compiled and verified at load)."""
    return None


class _Problem:
    """Arrays passed to the kernels for one model / target sequence / option set."""

    def __init__(self, model: RobotModel, targets: np.ndarray, options: IKOptions):
        c = model.chain
        self.chain = (c.placements, c.axes, c.types, c.q_index, c.tip)
        self.targets = np.ascontiguousarray(targets, dtype=float)
        self.lower, self.upper = np.array(model.lower), np.array(model.upper)
        self.w = np.array([options.pos_weight**2] * 3 + [options.rot_weight**2] * 3)
        self.vstep = np.full(model.nq, np.inf) if options.dt is None else np.array(model.velocity_limit) * options.dt
        self.seeds = options.restart_seeds(model)
        self.o = options
        self.gain_p = options.posture_weight / (options.posture_weight + 1e-4)
        self.gain_s = options.smooth_weight / (options.smooth_weight + 1e-4)
        T, n = len(targets), model.nq
        self.q, self.pos, self.rot = np.zeros((T, n)), np.zeros(T), np.zeros(T)
        self.it = np.zeros(T, dtype=np.int64)
        self.posture = None if options.posture is None else np.asarray(options.posture, dtype=float)

    def run(self, start: int, stop: int, q_prev: np.ndarray, gain_p: float) -> None:
        from rwsdk.ik.builtin_kernels import solve_range

        o = self.o
        posture = self.posture if self.posture is not None else q_prev
        solve_range(self.targets, start, stop, np.asarray(q_prev, float), self.seeds, self.lower, self.upper, self.vstep, self.w,
                    *self.chain, o.max_iters, o.pos_tol, o.rot_tol, posture, gain_p, self.gain_s, o.restart_interval,
                    self.q, self.pos, self.rot, self.it)  # fmt: skip

    def box(self, t: int) -> tuple[np.ndarray, np.ndarray]:
        if t == 0:
            return self.lower, self.upper
        prev = self.q[t - 1]
        return np.maximum(self.lower, prev - self.vstep), np.minimum(self.upper, prev + self.vstep)

    def resolve_collision_free(self, model: RobotModel, t: int, q_prev: np.ndarray) -> bool:
        """Try restarts at frame t; keep the converged collision-free one closest to q_prev."""
        from rwsdk.ik.builtin_kernels import nearest_turn, solve_frame, workspace

        o = self.o
        lo, hi = self.box(t)
        ws = workspace(len(lo), len(self.chain[2]))
        pull = self.posture if self.posture is not None else self.q[0]
        best, best_d = None, np.inf
        for s in self.seeds:
            q = np.clip(s, lo, hi)
            pos, rot, it = solve_frame(
                q, self.targets[t], lo, hi, self.w, *self.chain, o.max_iters, o.pos_tol, o.rot_tol, pull, 0.0, ws
            )
            self.it[t] += it
            nearest_turn(q, np.asarray(q_prev, float), self.lower, self.upper)
            d = float(np.sum((q - q_prev) ** 2))
            if pos < o.pos_tol and rot < o.rot_tol and d < best_d and not model.self_collision(q):
                best, best_d, best_err = q, d, (pos, rot)
        if best is None:
            return False
        self.q[t], (self.pos[t], self.rot[t]) = best, best_err
        return True


def solve(model: RobotModel, targets: np.ndarray, q_init: np.ndarray, options: IKOptions) -> BackendOutput:
    """Solve the sequence targets (T, 4, 4) [caller frame] from q_init (n,); see the module docstring."""
    pb = _Problem(model, targets, options)
    T = len(targets)
    if pb.posture is None:
        pb.run(0, 1, q_init, 0.0)
        pb.posture = pb.q[0].copy()
        if T > 1:
            pb.run(1, T, pb.q[0], pb.gain_p)
    else:
        pb.run(0, T, q_init, pb.gain_p)
    collision = None
    if options.avoid_self_collision and model.has_collision_geometry:
        collision = np.zeros(T, dtype=bool)
        repairs = 0
        for t in range(T):
            if not model.self_collision(pb.q[t]):
                continue
            q_prev = q_init if t == 0 else pb.q[t - 1]
            repairs += 1
            if repairs <= options.max_collision_repairs and pb.resolve_collision_free(model, t, q_prev):
                if t == 0 and options.posture is None:
                    pb.posture = pb.q[0].copy()
                if t + 1 < T:
                    pb.run(t + 1, T, pb.q[t], pb.gain_p)
            else:
                collision[t] = True
    return BackendOutput(pb.q, pb.pos, pb.rot, pb.it, collision)
