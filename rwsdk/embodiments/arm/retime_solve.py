"""The retiming loop of arm retargeting: solve, and where the arm lags behind reachable targets under its
velocity limits, stretch the demo there (:mod:`rwsdk.embodiments.arm.retime`), re-solve, grow the stretch
around frames that still lag, and keep the solve that reaches most of the in-reach frames."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.arm.retime import (
    RetimeOptions,
    interval_scale,
    moving,
    output_period,
    resample_grasp,
    scale_cap,
    scale_factors,
    speed_ratios,
    stretched_timeline,
)

if TYPE_CHECKING:
    from rwsdk.core.grasp import GraspAction
    from rwsdk.core.trajectory import RobotTrajectory
    from rwsdk.ik import IKOptions


def retime_solve(
    solve: Callable[[GraspAction, IKOptions, NDArray[np.float64] | None], RobotTrajectory], grasp: GraspAction,
    first: RobotTrajectory, ik_options: IKOptions, velocity_limit: NDArray[np.float64], options: RetimeOptions,
) -> RobotTrajectory:  # fmt: skip
    """``first`` (the solve of ``grasp`` under the velocity limits), or a retimed solve that reaches more of it.

    Args:
        solve: ``solve(grasp, ik_options, source_t)`` solves a grasp action under IK options (the arm's sequence IK,
            same base placement); ``source_t`` (M,) [s] is the source time of each of its frames (None: the source).
        grasp: the source grasp action (T frames).
        first: ``solve(grasp, ik_options, None)``.
        ik_options: the options of ``first``; ``dt`` None means no velocity limits (nothing to retime).
        velocity_limit: (n,) limits of the first n columns of q [rad/s or m/s].
        options: how far and how smoothly to stretch.

    Returns:
        A trajectory whose ``metadata["retime"]`` says what was done (``retimed``, ``reason``, ``stretch``:
        duration ratio, ``max_scale``: the largest local factor used, ``scale_cap``: the largest allowed
        (:func:`rwsdk.embodiments.arm.retime.scale_cap`), ``source_frames``, ``rounds``, ``reached_before`` /
        ``reached_after``: fractions of the in-reach frames converged free of self-collision, ``fps`` /
        ``source_fps``: frame rate [Hz] of the trajectory and mean rate of the source, None for one frame; a
        retimed ``fps`` is about ``min(1 / dt, source_fps, options.max_fps)``, never above ``options.max_fps``:
        :func:`rwsdk.embodiments.arm.retime.output_period`).
        When retimed, ``metadata["source_time"]`` (M,) [s] and ``metadata["time_scale"]`` (M,) map every frame back
        to the demo's clock. Otherwise ``first``'s arrays unchanged (same timestamps).
    """
    t, valid = grasp.timestamps, np.asarray(grasp.valid, bool)
    converged = _fine(first)
    if ik_options.dt is None or len(t) < 2:
        return _noted(first, "no velocity limits (IKOptions.dt is None)" if ik_options.dt is None else "one frame")
    if converged[valid].all():
        return _noted(first, "every frame converged free of self-collision under the velocity limits")
    free = solve(grasp, dataclasses.replace(ik_options, dt=None), None)
    reach = valid & np.asarray(free.converged, bool)  # frames the arm can reach when speed is free
    before = float(converged[reach].mean()) if reach.any() else 1.0
    if not (reach & ~converged).any():
        return _noted(first, "the frames that fail are out of reach even without velocity limits", before)
    nq = len(velocity_limit)
    ratio = speed_ratios(free.q[:, :nq], t, velocity_limit, reach)
    cap = scale_cap(ratio, options)
    scale = scale_factors(ratio, options)
    best, best_score = None, before
    target_period = output_period(t, ik_options.dt, options.max_fps)
    for r in range(options.rounds + 1):
        new_t, src, period = stretched_timeline(t, scale, target_period, 1.0 / options.max_fps)
        traj = solve(resample_grasp(grasp, new_t, src), dataclasses.replace(ik_options, dt=period), src)
        frame = np.clip(np.searchsorted(t, src + 1e-9, side="right") - 1, 0, len(t) - 1)  # source frame at or before
        target, ok = reach[frame], _fine(traj)
        score = float(ok[target].mean()) if target.any() else 1.0
        if score > best_score:
            meta = {"source_time": src.tolist(), "time_scale": interval_scale(t, scale, src).tolist()}
            best, best_score = (traj, meta, r, float(new_t[-1] - t[0]) / float(t[-1] - t[0]), 1.0 / period), score
        lag = target & ~ok
        if not lag.any():
            break
        grow = np.zeros(len(scale), bool)
        grow[np.clip(frame[lag], 0, len(scale) - 1)] = True
        grow = moving(grow.astype(float), 3 * options.smooth_frames, np.max) > 0
        grown = np.where(grow, np.minimum(scale * options.growth, cap), scale)
        if np.array_equal(grown, scale):  # every lagging stretch is at the cap: more rounds cannot help
            break
        scale = grown
    if best is None:
        return _noted(first, "retiming did not converge more frames", before)
    traj, meta, rounds, stretch, fps = best
    info = {
        "retimed": True, "reason": "velocity limits bind", "stretch": stretch, "max_scale": float(max(meta["time_scale"])),
        "scale_cap": cap,
        "source_frames": len(t), "rounds": rounds, "reached_before": before, "reached_after": best_score,
        "fps": fps, "source_fps": (len(t) - 1) / float(t[-1] - t[0]),
    }  # fmt: skip
    return dataclasses.replace(traj, metadata={**traj.metadata, **meta, "retime": info})


def _fine(traj: RobotTrajectory) -> NDArray[np.bool_]:
    """(T,) frames of ``traj`` that converged in a configuration free of self-collision."""
    return np.asarray(traj.converged, bool) & ~np.asarray(traj.self_collision, bool)


def _noted(traj: RobotTrajectory, reason: str, reached: float | None = None) -> RobotTrajectory:
    """``traj`` unchanged but for ``metadata["retime"]`` saying it was not retimed and why."""
    t = traj.timestamps
    fps = (len(t) - 1) / float(t[-1] - t[0]) if len(t) > 1 else None
    info = {"retimed": False, "reason": reason, "stretch": 1.0, "max_scale": 1.0, "scale_cap": 1.0,
            "source_frames": traj.num_frames, "rounds": 0, "reached_before": reached, "reached_after": reached,
            "fps": fps, "source_fps": fps}  # fmt: skip
    return dataclasses.replace(traj, metadata={**traj.metadata, "retime": info})
