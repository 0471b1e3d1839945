"""Embodiment retargeting checks: IK round trips, limits on unreachable targets, typed errors, serialisation.

Each is written once over :class:`rwsdk.conformance.frames.FrameRetargeting` (an arm's RobotModel TCP and its
``retarget_actions``, a hand's fingertips, a humanoid's body points alike); ``ik`` embodiments (GraspAction input)
also get their grasp API's typed errors and the bundled demo in the serialisation check.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rwsdk.conformance import checks_embodiment_frames as frames
from rwsdk.conformance.context import Context
from rwsdk.conformance.fixtures import canonical_demo, world_demo
from rwsdk.conformance.frames import trajectory_q
from rwsdk.conformance.registry import CheckFailed, check
from rwsdk.conventions import rotation_angle
from rwsdk.plugins.capabilities import has_capability
from rwsdk.retargeting import retarget

ROUNDTRIP_RATE = 0.95
RESIDUAL_TOL = 1e-6  # [m] reported residual vs independent FK


def _targets(fk: Any, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """Frame positions (T, F, 3) and, oriented, rotations (T, F, 3, 3) of configurations Q (T, n)."""
    pos = np.stack([np.asarray(fk.frame_positions(q), float) for q in Q])
    if not getattr(fk, "oriented", False):
        return pos, None
    return pos, np.stack([np.asarray(fk.frame_rotations(q), float) for q in Q])


@check("embodiment.ik_roundtrip", "embodiment", requires=("kinematics|frame_kinematics", "ik|frame_kinematics"))
def ik_roundtrip(ctx: Context) -> tuple[str, dict]:
    """FK of in-limit configurations -> the embodiment's retargeting -> FK: >= 95% of the configurations reached within
    the adapter's bound (worst frame; rotation too for oriented frames), the mean within its mean bound, every q inside
    the limits, and a reported TCP residual equal to an independent FK."""
    fk = ctx.frames()
    tol = dict(fk.roundtrip_tol)
    Q = np.asarray(fk.sample_configurations(ctx.rng(5), ctx.samples_n), float)
    targets, rots = _targets(fk, Q)
    traj = fk.retarget_frames(targets, rots, sequence=False)
    reached = np.asarray(fk.trajectory_frame_positions(traj), float)
    cols = [list(fk.frame_names).index(f) for f in fk.roundtrip_frames]
    err_all = np.linalg.norm(reached - targets, axis=-1)  # (T, F)
    err = err_all[:, cols]
    q_back = trajectory_q(traj, tuple(fk.joint_names))
    inside = np.all((q_back >= fk.lower - 1e-9) & (q_back <= fk.upper + 1e-9), axis=1)
    ok_t = (err.max(axis=1) < tol["max"]) & inside
    details: dict[str, Any] = {
        "configurations": len(Q), "err_mean_m": float(err.mean()), "err_max_m": float(err.max()),
        "tol_max_m": tol["max"], "outside_limits": int((~inside).sum()),
    }  # fmt: skip
    if "mean" in tol:
        details["tol_mean_m"] = tol["mean"]
    if rots is not None and "rot" in tol:
        got = np.asarray(fk.trajectory_frame_rotations(traj), float)
        rot = rotation_angle(np.swapaxes(got, -1, -2) @ rots)[:, cols]
        ok_t &= rot.max(axis=1) < tol["rot"]
        details.update(rot_err_max_rad=float(rot.max()), tol_rot_rad=tol["rot"])
    ok = int(ok_t.sum())
    details.update(reached=ok, rate=ok / len(Q))
    frame = getattr(fk, "residual_frame", None)
    if frame is not None and traj.pos_residual is not None:
        reported = np.asarray(traj.pos_residual, float)
        own = err_all[:, list(fk.frame_names).index(frame)]
        finite = np.isfinite(reported)
        details["residual_report_err"] = float(np.abs(reported[finite] - own[finite]).max(initial=0.0))
        if details["residual_report_err"] > RESIDUAL_TOL:
            raise CheckFailed(
                f"reported pos_residual differs from independent FK by {details['residual_report_err']:.3g} m", **details
            )
    if not inside.all():
        raise CheckFailed(f"{int((~inside).sum())} retargeted configurations leave the joint limits", **details)
    if "mean" in tol and err.mean() > tol["mean"]:
        raise CheckFailed(f"mean frame error {err.mean():.4f} m > {tol['mean']} m", **details)
    if ok / len(Q) < ROUNDTRIP_RATE:
        raise CheckFailed(f"reached {ok}/{len(Q)} configurations ({ok / len(Q):.0%} < {ROUNDTRIP_RATE:.0%})", **details)
    return (
        f"FK -> retarget -> FK on {len(Q)} configurations x {len(cols)} frames (seed {ctx.seed}): reached {ok}, "
        f"mean {err.mean() * 1e3:.2f} mm, max {err.max() * 1e3:.2f} mm (tol {tol['max'] * 1e3:g} mm)",
        details,
    )


@check("embodiment.unreachable_within_limits", "embodiment", requires=("kinematics|frame_kinematics", "ik|frame_kinematics"))
def unreachable_within_limits(ctx: Context) -> str:
    """For frame targets 5 m from the neutral pose (random rotations for oriented frames; one invalid NaN frame where
    the adapter takes them) q stays finite and within limits, and no frame claims to reach them."""
    from scipy.spatial.transform import Rotation

    fk = ctx.frames()
    rng = ctx.rng(6)
    base = np.asarray(fk.frame_positions(fk.neutral()), float)
    d = rng.normal(size=(6, *base.shape))
    targets = base + 5.0 * d / np.linalg.norm(d, axis=-1, keepdims=True)
    rots = None
    if getattr(fk, "oriented", False):
        rots = Rotation.random(6 * len(base), random_state=int(rng.integers(2**31))).as_matrix().reshape(6, len(base), 3, 3)
    invalid = bool(getattr(fk, "invalid_frames", False))
    if invalid:
        targets[3] = np.nan
        if rots is not None:
            rots[3] = np.nan
    traj = fk.retarget_frames(targets, rots, sequence=True)
    q = trajectory_q(traj, tuple(fk.joint_names))
    limits = ctx.plugin.joint_limits() if has_capability(ctx.plugin, "joint_limits") else (fk.lower, fk.upper)
    lo, hi = (np.asarray(x, float) for x in limits)
    if not np.isfinite(q).all():
        raise CheckFailed("q holds NaN or inf for targets 5 m away" + (" / an invalid frame" if invalid else ""))
    out = np.argwhere((q < lo - 1e-9) | (q > hi + 1e-9))
    if len(out):
        f, j = out[0]
        first = f"frame {f} {fk.joint_names[j]}={q[f, j]:.4g} not in [{lo[j]:.4g}, {hi[j]:.4g}]"
        raise CheckFailed(f"{len(out)} joint values outside limits, first {first}")
    if getattr(fk, "residual_frame", None) is not None and np.asarray(traj.converged).any():
        raise CheckFailed(f"frames {np.flatnonzero(traj.converged).tolist()} claim convergence for targets 5 m away / invalid")
    return f"6 frames of targets 5 m away{' (one invalid)' if invalid else ''}: q finite and within limits"


@check("embodiment.typed_errors", "embodiment", requires=("kinematics|frame_kinematics",))
def typed_errors(ctx: Context) -> str:
    """Bad input (NaN / inf / wrong-shape q; a grasp or demo in the wrong frame, a wrong type) raises a typed rwsdk error."""
    fk, p = ctx.frames(), ctx.plugin
    n = len(fk.joint_names)
    problems: list[str] = []
    expect = frames.expect_typed_error
    expect("frame_positions(NaN q)", lambda: fk.frame_positions(np.full(n, np.nan)), (), problems)
    expect("frame_positions(inf q)", lambda: fk.frame_positions(np.full(n, np.inf)), (), problems)
    expect(f"frame_positions(q of {n + 1} values)", lambda: fk.frame_positions(np.zeros(n + 1)), (), problems)
    expect("frame_jacobians((n, 1) q)", lambda: fk.frame_jacobians(np.zeros((n, 1))), (), problems)
    expect("frame_jacobians(NaN q)", lambda: fk.frame_jacobians(np.full(n, np.nan)), (), problems)
    if "kinematics" in ctx.declaration.capabilities:
        m = ctx.model()
        expect("fk_batch((T, n, 1) Q)", lambda: m.fk_batch(np.zeros((3, n, 1))), (), problems)
    if "ik" in ctx.declaration.capabilities:
        from rwsdk.core.grasp import GraspAction

        m = ctx.model()
        pose = m.fk(m.neutral())[None]
        world = GraspAction(side="right", timestamps=np.zeros(1), ee_poses=pose, closure=np.zeros(1), frame="world")
        expect("retarget_actions(grasp in the world frame)", lambda: p.retarget_actions(world), (), problems)
        expect("retarget_actions(an ndarray)", lambda: p.retarget_actions(pose), (TypeError,), problems)
        expect("retarget(demo in the world frame)", lambda: p.retarget(world_demo(ctx.seed)), (), problems)
    else:
        expect("retarget(an ndarray)", lambda: p.retarget(np.zeros((3, 21, 3))), (TypeError,), problems)
    if problems:
        raise CheckFailed("; ".join(problems), problems=problems)
    return "every bad input raised a typed error"


@check("embodiment.trajectory_roundtrip", "embodiment", requires=("kinematics|frame_kinematics", "ik|frame_kinematics"))
def trajectory_roundtrip(ctx: Context) -> str:
    """A retargeted trajectory (an 8-frame motion from the neutral pose; for ``ik`` embodiments the bundled demo too)
    saves with rwsdk.save and reloads identical."""
    from rwsdk.conformance.compare import differences
    from rwsdk.io.native import load_trajectory, save

    fk = ctx.frames()
    q1 = np.asarray(fk.sample_configurations(ctx.rng(8), 1), float)[0]
    targets, rots = _targets(fk, np.linspace(np.asarray(fk.neutral(), float), q1, 8))
    trajs = [fk.retarget_frames(targets, rots, sequence=True)]
    if "ik" in ctx.declaration.capabilities:
        trajs.append(retarget(canonical_demo(ctx.seed), ctx.plugin))
    for i, traj in enumerate(trajs):
        path = save(traj, ctx.tmpdir / f"trajectory_{i}.npz")
        diff = differences(traj, load_trajectory(path), "RobotTrajectory")
        if diff:
            raise CheckFailed("reloaded trajectory differs: " + "; ".join(diff))
    return f"{len(trajs)} trajectories ({', '.join(str(t.num_frames) for t in trajs)} frames) reload identical"
