"""Quality metrics of a retargeted trajectory: the numbers every report carries.

All metrics are computed from the trajectory's own arrays, so a report can be recomputed from a
saved trajectory file and checked against it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.core.trajectory import RobotTrajectory
from rwsdk.core.validation import filled
from rwsdk.errors import ValidationError


def _nanmax(x: NDArray) -> float | None:
    x = x[np.isfinite(x)]
    return float(x.max()) if len(x) else None


def _nanmean(x: NDArray) -> float | None:
    x = x[np.isfinite(x)]
    return float(x.mean()) if len(x) else None


def gripper_switches(gripper: NDArray | None, threshold: float = 0.5) -> int:
    """Number of open<->closed transitions of a closure signal in [0, 1]."""
    if gripper is None or len(gripper) < 2:
        return 0
    closed = gripper >= threshold
    return int(np.count_nonzero(closed[1:] != closed[:-1]))


def grasp_segments(gripper: NDArray | None) -> list[list[int]]:
    """``[[start, end), ...]`` frame runs where the gripper is fully closed (closure >= 1 - 1e-9): the holds
    of the grasp estimator (its closure is 1 exactly on hold frames, ramps below 1 around them); [] without
    a gripper."""
    from rwsdk.core.runs import true_runs

    if gripper is None or len(gripper) == 0:
        return []
    return [[a, b] for a, b in true_runs(np.asarray(gripper, float) >= 1.0 - 1e-9)]


def source_segments(segments: list[list[int]], source_time: Any, num_frames: int) -> list[list[float]] | None:
    """Segments of a retimed trajectory on the demo's clock: ``[[t_first, t_last], ...]`` [s], the source
    times (``metadata["source_time"]`` (M,), what each frame plays) of each segment's first and last frame;
    None when the trajectory was not retimed."""
    if source_time is None:
        return None
    st = np.asarray(source_time, float)
    if st.shape != (num_frames,):
        raise ValidationError("RobotTrajectory.metadata['source_time']", f"shape ({num_frames},)", f"shape {st.shape}")
    return [[float(st[a]), float(st[b - 1])] for a, b in segments]


def frames_within(residual: NDArray, tol: float) -> int:
    """Frames whose residual (T,) is below ``tol`` (NaN, i.e. not solved, never is)."""
    r = np.asarray(residual, float)
    return int(np.count_nonzero(np.isfinite(r) & (r < tol)))


def jerk(q: NDArray, timestamps: NDArray) -> float | None:
    """Mean |third time derivative| of the joints [unit/s^3] (finite differences, mean dt)."""
    if len(q) < 4:
        return None
    dt = float(np.mean(np.diff(timestamps)))
    return float(np.abs(np.diff(q, n=3, axis=0)).mean() / dt**3)


def limit_margin(q: NDArray, lower: NDArray, upper: NDArray) -> tuple[float, int]:
    """(smallest distance to a limit over the whole trajectory, frames with a violation).

    ``lower``/``upper`` (k,) cover the first k <= n columns of ``q`` (T, n), e.g. the arm joints
    of an arm + gripper trajectory.
    """
    lower = np.asarray(lower, float)
    upper = np.asarray(upper, float)
    k = lower.shape[0] if lower.ndim == 1 else -1
    if lower.ndim != 1 or upper.shape != lower.shape or not 0 < k <= q.shape[1]:
        raise ValidationError("limits", f"two arrays of shape (k,), k <= {q.shape[1]}", f"{lower.shape} and {upper.shape}")
    q = q[:, :k]
    margin = np.minimum(q - lower, upper - q)
    return float(margin.min()), int(np.count_nonzero((margin < -1e-9).any(axis=1)))


def trajectory_report(
    traj: RobotTrajectory,
    lower: NDArray | None = None,
    upper: NDArray | None = None,
) -> dict[str, Any]:
    """The per-embodiment report of ``rwsdk retarget`` (``report.json``).

    Keys: embodiment, frames, converged_frames, max/mean pos_err_m, max/mean rot_err_rad,
    limit_violations (frames), min_limit_margin, self_collisions (frames), gripper_switches,
    grasp_segments (``[[start, end), ...]`` trajectory frames where the gripper is fully closed; a retimed
    trajectory adds grasp_segments_source_s, the same holds in seconds on the demo's clock),
    jerk, ms_per_frame, backend; frames_within_2mm / frames_within_20mrad / frames_within_2mm_20mrad (frames
    whose position / orientation residual to the gripper target is below 2 mm / 20 mrad / both) and filter (the
    smoothing of the targets before IK, ``metadata["filter"]``; None for kinds that record none).
    ``lower``/``upper`` (k,) cover the first k columns of ``traj.q``;
    without them the trajectory's own ``limit_violation`` flags are counted.
    """
    if lower is not None and upper is not None:
        margin, violations = limit_margin(traj.q, lower, upper)
    else:
        margin, violations = None, int(filled(traj.limit_violation, "RobotTrajectory.limit_violation").sum())
    holds = grasp_segments(traj.gripper)
    pos = filled(traj.pos_residual, "RobotTrajectory.pos_residual")
    rot = filled(traj.rot_residual, "RobotTrajectory.rot_residual")
    retimed = source_segments(holds, traj.metadata.get("source_time"), traj.num_frames)
    return {
        "embodiment": traj.embodiment,
        "frames": traj.num_frames,
        "converged_frames": int(filled(traj.converged, "RobotTrajectory.converged").sum()),
        "frames_within_2mm": frames_within(pos, 2e-3),
        "frames_within_20mrad": frames_within(rot, 20e-3),
        "frames_within_2mm_20mrad": frames_within(np.where(np.nan_to_num(rot, nan=np.inf) < 20e-3, pos, np.nan), 2e-3),
        "filter": traj.metadata.get("filter"),
        "max_pos_err_m": _nanmax(filled(traj.pos_residual, "RobotTrajectory.pos_residual")),
        "mean_pos_err_m": _nanmean(filled(traj.pos_residual, "RobotTrajectory.pos_residual")),
        "max_rot_err_rad": _nanmax(filled(traj.rot_residual, "RobotTrajectory.rot_residual")),
        "mean_rot_err_rad": _nanmean(filled(traj.rot_residual, "RobotTrajectory.rot_residual")),
        "limit_violations": violations,
        "min_limit_margin": margin,
        "self_collisions": int(filled(traj.self_collision, "RobotTrajectory.self_collision").sum()),
        "gripper_switches": gripper_switches(traj.gripper),
        "grasp_segments": holds,
        **({"grasp_segments_source_s": retimed} if retimed is not None else {}),
        "jerk": jerk(traj.q, traj.timestamps),
        "ms_per_frame": traj.metadata.get("ms_per_frame"),
        "backend": traj.metadata.get("backend"),
        # kind-specific metrics the embodiment computed (e.g. hand_metrics, humanoid_metrics)
        **{k: v for k, v in traj.metadata.items() if k.endswith("_metrics") and isinstance(v, dict)},
    }
