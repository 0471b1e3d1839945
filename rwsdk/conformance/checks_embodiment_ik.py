"""Embodiment retargeting checks: IK round trips, limits on unreachable targets, typed errors, serialisation."""

from __future__ import annotations

from typing import Any

import numpy as np

from rwsdk.conformance import checks_embodiment_frames as frames
from rwsdk.conformance.context import Context
from rwsdk.conformance.fixtures import arm_columns, canonical_demo, grasp_from_poses, random_configurations, world_demo
from rwsdk.conformance.registry import CheckFailed, check
from rwsdk.conventions import pose_errors
from rwsdk.plugins.capabilities import has_capability
from rwsdk.retargeting import retarget

ROUNDTRIP_RATE = 0.95
POS_OK, ROT_OK = 1e-3, 1e-2  # [m], [rad]: a reached pose
RESIDUAL_TOL = 1e-6  # reported residual vs independent FK


@check("embodiment.ik_roundtrip", "embodiment", requires=("kinematics|frame_kinematics", "ik|frame_kinematics"))
def ik_roundtrip(ctx: Context) -> tuple[str, dict]:
    """retarget_actions reaches >= 95% of random reachable poses (FK of seeded collision-free q) within 1 mm / 0.01 rad,
    and its reported residuals equal an independent FK."""
    if "kinematics" not in ctx.declaration.capabilities:
        return frames.ik_roundtrip(ctx)
    m = ctx.model()
    Q = random_configurations(m, ctx.rng(5), ctx.samples_n)
    targets = m.fk_batch(Q)
    ok, worst_report = 0, 0.0
    for T in targets:
        traj = ctx.plugin.retarget_actions(grasp_from_poses(T[None]))
        q = arm_columns(traj, m.joint_names)[0]
        pos, rot = (float(e) for e in pose_errors(m.fk(q), T))
        ok += pos < POS_OK and rot < ROT_OK
        if traj.pos_residual is not None and np.isfinite(traj.pos_residual[0]):
            worst_report = max(worst_report, abs(float(traj.pos_residual[0]) - pos))
    rate = ok / len(targets)
    details = {"poses": len(targets), "reached": ok, "rate": rate, "residual_report_err": worst_report}
    if worst_report > RESIDUAL_TOL:
        raise CheckFailed(f"reported pos_residual differs from independent FK by {worst_report:.3g} m", **details)
    if rate < ROUNDTRIP_RATE:
        raise CheckFailed(f"reached {ok}/{len(targets)} reachable poses ({rate:.0%} < {ROUNDTRIP_RATE:.0%})", **details)
    return f"reached {ok}/{len(targets)} random reachable poses (seed {ctx.seed})", details


def _unreachable(m: Any, rng: np.random.Generator, n: int) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    base = m.base_pose[:3, 3]
    d = rng.normal(size=(n, 3))
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, 3] = base + 5.0 * d / np.linalg.norm(d, axis=1, keepdims=True)
    T[:, :3, :3] = Rotation.random(n, random_state=int(rng.integers(2**31))).as_matrix()
    return T


@check("embodiment.unreachable_within_limits", "embodiment", requires=("kinematics|frame_kinematics", "ik|frame_kinematics"))
def unreachable_within_limits(ctx: Context) -> str:
    """For targets 5 m away (and an invalid NaN frame) q stays finite and within limits, and no frame claims convergence."""
    if "kinematics" not in ctx.declaration.capabilities:
        return frames.unreachable_within_limits(ctx)
    m = ctx.model()
    T = _unreachable(m, ctx.rng(6), 6)
    T[3] = np.nan
    valid = np.ones(len(T), bool)
    valid[3] = False
    traj = ctx.plugin.retarget_actions(grasp_from_poses(T, valid=valid))
    q = arm_columns(traj, m.joint_names)
    lo, hi = (
        np.asarray(x) for x in (ctx.plugin.joint_limits() if has_capability(ctx.plugin, "joint_limits") else (m.lower, m.upper))
    )
    if not np.isfinite(q).all():
        raise CheckFailed("q holds NaN or inf for unreachable / invalid targets")
    out = np.argwhere((q < lo - 1e-9) | (q > hi + 1e-9))
    if len(out):
        f, j = out[0]
        first = f"frame {f} {m.joint_names[j]}={q[f, j]:.4g} not in [{lo[j]:.4g}, {hi[j]:.4g}]"
        raise CheckFailed(f"{len(out)} joint values outside limits, first {first}")
    if np.asarray(traj.converged).any():
        raise CheckFailed(f"frames {np.flatnonzero(traj.converged).tolist()} claim convergence for targets 5 m away / invalid")
    return "6 frames (5 unreachable, 1 invalid): q within limits, none converged"


@check("embodiment.typed_errors", "embodiment", requires=("kinematics|frame_kinematics",))
def typed_errors(ctx: Context) -> str:
    """Bad input (NaN / wrong-shape q, a grasp or demo in the wrong frame, a wrong type) raises a typed rwsdk error."""
    if "kinematics" not in ctx.declaration.capabilities:
        return frames.typed_errors(ctx)
    m, p, n = ctx.model(), ctx.plugin, ctx.model().nq
    problems: list[str] = []
    frames.expect_typed_error("fk(NaN q)", lambda: m.fk(np.full(n, np.nan)), (), problems)
    frames.expect_typed_error("fk(inf q)", lambda: m.fk(np.full(n, np.inf)), (), problems)
    frames.expect_typed_error(f"fk(q of {n + 1} values)", lambda: m.fk(np.zeros(n + 1)), (), problems)
    frames.expect_typed_error("jacobian((n, 1) q)", lambda: m.jacobian(np.zeros((n, 1))), (), problems)
    frames.expect_typed_error("fk_batch((T, n, 1) Q)", lambda: m.fk_batch(np.zeros((3, n, 1))), (), problems)
    if "ik" in ctx.declaration.capabilities:
        pose = m.fk(m.neutral())[None]
        from rwsdk.core.grasp import GraspAction

        world = GraspAction(side="right", timestamps=np.zeros(1), ee_poses=pose, closure=np.zeros(1), frame="world")
        frames.expect_typed_error("retarget_actions(grasp in the world frame)", lambda: p.retarget_actions(world), (), problems)
        frames.expect_typed_error("retarget_actions(an ndarray)", lambda: p.retarget_actions(pose), (TypeError,), problems)
    frames.expect_typed_error("retarget(demo in the world frame)", lambda: p.retarget(world_demo(ctx.seed)), (), problems)
    if problems:
        raise CheckFailed("; ".join(problems), problems=problems)
    return "every bad input raised a typed error"


@check("embodiment.trajectory_roundtrip", "embodiment", requires=("kinematics|frame_kinematics", "ik|frame_kinematics"))
def trajectory_roundtrip(ctx: Context) -> str:
    """A retargeted trajectory (8 frames, and the bundled demo) saves with rwsdk.save and reloads identical."""
    if "kinematics" not in ctx.declaration.capabilities:
        return frames.trajectory_roundtrip(ctx)
    from rwsdk.conformance.compare import differences
    from rwsdk.io.native import load_trajectory, save

    m = ctx.model()
    q1 = random_configurations(m, ctx.rng(8), 1)[0]
    trajs = [ctx.plugin.retarget_actions(grasp_from_poses(m.fk_batch(np.linspace(m.neutral(), q1, 8))))]
    try:
        demo = canonical_demo(ctx.seed)
    except Exception:  # pragma: no cover - the synthetic demo is core
        demo = None
    if demo is not None:
        trajs.append(retarget(demo, ctx.plugin))
    for i, traj in enumerate(trajs):
        path = save(traj, ctx.tmpdir / f"trajectory_{i}.npz")
        diff = differences(traj, load_trajectory(path), "RobotTrajectory")
        if diff:
            raise CheckFailed("reloaded trajectory differs: " + "; ".join(diff))
    return f"{len(trajs)} trajectories ({', '.join(str(t.num_frames) for t in trajs)} frames) reload identical"
