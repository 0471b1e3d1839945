"""The frame loop shared by the differential-IK backends (pink, mink, placo).

Each of those libraries solves one linearised QP per call; this loop iterates it per frame until the
pose meets the tolerances (errors measured with the RobotModel's compiled chain, a few microseconds, so
the loop adds little to the libraries' own cost; ``IKResult.check`` re-measures them with Pinocchio), warm-starts each frame
from the previous one, restarts a frame whose warm start fails from the same deterministic seeds as the
built-in solver (a restart replaces the warm start only if it converges, except on frame 0, so that
unreachable stretches stay continuous), and clips every iterate into the position / velocity box of the frame.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from rwsdk.ik.backends import BackendOutput

if TYPE_CHECKING:
    from rwsdk.ik.options import IKOptions
    from rwsdk.kinematics.model import RobotModel


class StepSolver(Protocol):
    """One backend's QP step, in the caller's joint order."""

    def set_target(self, tcp_target: np.ndarray, posture: np.ndarray) -> None:
        """tcp_target (4, 4) in the caller frame; posture (n,)."""

    def step(self, q: np.ndarray) -> np.ndarray:
        """One QP iteration from q (n,); returns the next q (n,)."""


def _iterate(residual: Any, solver: StepSolver, q: np.ndarray, target: np.ndarray, lo: np.ndarray, hi: np.ndarray,
             options: IKOptions) -> tuple[np.ndarray, float, float, int]:  # fmt: skip
    q = np.clip(q, lo, hi)
    stop_pos, stop_rot = 0.1 * options.pos_tol, 0.1 * options.rot_tol
    best = (np.inf, q, np.inf, np.inf)
    it = 0
    while True:
        pos, rot = residual(q, target)
        cost = (options.pos_weight * pos) ** 2 + (options.rot_weight * rot) ** 2
        if cost < best[0]:
            best = (cost, q, pos, rot)
        if (pos < stop_pos and rot < stop_rot) or it >= options.max_iters:
            break
        q = np.clip(solver.step(q), lo, hi)
        it += 1
    return best[1], best[2], best[3], it


def run_frames(
    model: RobotModel, targets: np.ndarray, q_init: np.ndarray, options: IKOptions, solver: StepSolver
) -> BackendOutput:
    """Solve targets (T, 4, 4) from q_init (n,) with ``solver``; see the module docstring."""
    T, n = len(targets), model.nq
    q_out, pos_out, rot_out = np.zeros((T, n)), np.zeros(T), np.zeros(T)
    it_out = np.zeros(T, dtype=np.int64)
    seeds = options.restart_seeds(model)
    vstep = np.full(n, np.inf) if options.dt is None else np.asarray(model.velocity_limit) * options.dt
    posture = None if options.posture is None else np.asarray(options.posture, dtype=float)
    from rwsdk.kinematics.chain_kernels import ChainResidual

    residual = ChainResidual(model.chain)
    prev = q_init
    stale = -1  # frames since restarts last failed (-1: they did not, or a frame converged since)
    failed_cost = 0.0  # residual cost of the frame whose restarts failed
    w = options.pos_weight**2, options.rot_weight**2
    for t in range(T):
        lo, hi = (
            (model.lower, model.upper)
            if t == 0
            else (np.maximum(model.lower, prev - vstep), np.minimum(model.upper, prev + vstep))
        )
        solver.set_target(targets[t], prev if posture is None else posture)
        q, pos, rot, it = _iterate(residual, solver, prev, targets[t], lo, hi, options)
        ok = pos < options.pos_tol and rot < options.rot_tol
        if ok:
            stale = -1
        elif 0 <= stale < options.restart_interval and w[0] * pos**2 + w[1] * rot**2 >= 0.25 * failed_cost:
            stale += 1
        else:
            best_d = float(np.sum((q - prev) ** 2))
            for s in seeds:
                q2, p2, r2, i2 = _iterate(residual, solver, np.clip(s, lo, hi), targets[t], lo, hi, options)
                it += i2
                ok2 = p2 < options.pos_tol and r2 < options.rot_tol
                d2 = float(np.sum((q2 - prev) ** 2))
                smaller = w[0] * p2**2 + w[1] * r2**2 < w[0] * pos**2 + w[1] * rot**2
                if (ok2 and (not ok or d2 < best_d)) or (t == 0 and not ok and not ok2 and smaller):
                    q, pos, rot, ok, best_d = q2, p2, r2, ok2, d2
            stale = -1 if ok else 0
            failed_cost = w[0] * pos**2 + w[1] * rot**2
        if t == 0 and posture is None:
            posture = q.copy()
        q_out[t], pos_out[t], rot_out[t], it_out[t] = q, pos, rot, it
        prev = q
    return BackendOutput(q_out, pos_out, rot_out, it_out, None)
