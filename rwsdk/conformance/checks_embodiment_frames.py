"""The kinematic embodiment checks on the ``frame_kinematics`` capability (see :mod:`rwsdk.conformance.frames`).

Each function is the body of the check of the same name in ``checks_embodiment_model`` / ``checks_embodiment_ik``
for an embodiment that has no RobotModel; the check ids, results and rules stay the same, with frame
positions (F, 3) in place of the TCP pose.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from rwsdk.conformance.context import Context
from rwsdk.conformance.registry import CheckFailed
from rwsdk.plugins.capabilities import has_capability

JAC_TOL = 1e-5  # [m/rad] point Jacobian vs central differences, eps = 1e-6 (as for the TCP Jacobian)
ROUNDTRIP_RATE = 0.95
ROUNDTRIP_N = 24  # configurations per round trip (one retargeted sequence)


def expect_typed_error(label: str, fn: Callable[[], Any], allow: tuple[type, ...], problems: list[str]) -> None:
    """Call ``fn``; append to ``problems`` unless it raised an :mod:`rwsdk.errors` error or one of ``allow``."""
    from rwsdk.errors import RwsdkError

    try:
        fn()
    except (RwsdkError, *allow):
        return
    except Exception as exc:
        problems.append(f"{label}: raised {type(exc).__name__} ({exc}), expected an rwsdk.errors error")
        return
    problems.append(f"{label}: accepted without an error")


def posture_problems(plugin: Any, joint_names: Any, neutral: Any, lo: np.ndarray, hi: np.ndarray, source: str) -> list[str]:
    """Problems of ``neutral`` and the plugin's ``info()['home']`` against [lo, hi], and of ``joint_limits()``
    against them (``source`` names where lo / hi come from, for the message)."""
    problems = []
    for label, q in (("neutral()", neutral), ("info()['home']", plugin.info().get("home"))):
        if q is None:
            continue
        q = np.asarray(q, float)
        if q.shape != lo.shape:
            problems.append(f"{label} has shape {q.shape}, expected {lo.shape}")
            continue
        out = [f"{joint_names[i]}={q[i]:.4g} not in [{lo[i]:.4g}, {hi[i]:.4g}]" for i in np.flatnonzero((q < lo) | (q > hi))]
        if out:
            problems.append(f"{label}: " + ", ".join(out))
    if has_capability(plugin, "joint_limits"):
        pl, pu = plugin.joint_limits()
        if not (np.array_equal(pl, lo) and np.array_equal(pu, hi)):
            problems.append(f"joint_limits() differs from {source} lower / upper")
    return problems


def _uniform(fk: Any, rng: np.random.Generator, n: int, margin: float = 0.05) -> np.ndarray:
    lo, hi = np.asarray(fk.lower, float), np.asarray(fk.upper, float)
    span = hi - lo
    return rng.uniform(lo + margin * span, hi - margin * span, (n, len(lo)))


def _columns(traj: Any, joint_names: tuple[str, ...]) -> np.ndarray:
    idx = [list(traj.joint_names).index(j) for j in joint_names]
    return np.asarray(traj.q)[:, idx]


def neutral_within_limits(ctx: Context) -> str:
    fk = ctx.frames()
    lo, hi = np.asarray(fk.lower, float), np.asarray(fk.upper, float)
    bad = [fk.joint_names[i] for i in np.flatnonzero(~(np.isfinite(lo) & np.isfinite(hi) & (lo < hi)))]
    if bad:
        raise CheckFailed(f"joints {bad} have no finite range lower < upper")
    problems = posture_problems(ctx.plugin, fk.joint_names, fk.neutral(), lo, hi, "the frame kinematics'")
    cols = list(getattr(ctx.plugin, "joint_names", fk.joint_names))
    if cols[: len(fk.joint_names)] != list(fk.joint_names):
        problems.append(f"trajectory columns {cols} do not start with the kinematic joints {list(fk.joint_names)}")
    if problems:
        raise CheckFailed("; ".join(problems))
    return f"{len(lo)} joints, {len(fk.frame_names)} frames, neutral inside limits"


def fk_deterministic(ctx: Context) -> str:
    fk = ctx.frames()
    Q = _uniform(fk, ctx.rng(3), 10)
    first = np.stack([fk.frame_positions(q) for q in Q])
    again = np.stack([fk.frame_positions(q) for q in Q[::-1]])[::-1]
    F = len(fk.frame_names)
    if first.shape != (10, F, 3):
        raise CheckFailed(f"frame_positions returns shape {first.shape[1:]}, expected ({F}, 3)")
    if not np.isfinite(first).all():
        raise CheckFailed("frame_positions returns NaN or inf for in-limit q")
    if not np.array_equal(first, again):
        raise CheckFailed(f"frame_positions(q) changed between calls by up to {np.abs(first - again).max():.3g}")
    spread = float(np.ptp(first, axis=0).max())
    if spread == 0.0:
        raise CheckFailed("frame_positions does not depend on q")
    return f"10 configurations x {F} frames, repeated calls bit-identical"


def jacobian_fd(ctx: Context) -> tuple[str, dict]:
    fk, eps = ctx.frames(), 1e-6
    n, F = len(fk.joint_names), len(fk.frame_names)
    worst = 0.0
    for q in _uniform(fk, ctx.rng(4), 10, margin=0.01):
        J = np.asarray(fk.frame_jacobians(q), float)
        if J.shape != (F, 3, n):
            raise CheckFailed(f"frame_jacobians has shape {J.shape}, expected ({F}, 3, {n})")
        fd = np.empty((F, 3, n))
        for i in range(n):
            dq = np.zeros(n)
            dq[i] = eps
            fd[:, :, i] = (fk.frame_positions(q + dq) - fk.frame_positions(q - dq)) / (2 * eps)
        worst = max(worst, float(np.abs(J - fd).max()))
    if worst > JAC_TOL:
        raise CheckFailed(f"frame_jacobians differ from finite differences by {worst:.3g} (tol {JAC_TOL:g})", max_err=worst)
    return f"10 configurations x {F} frames, max err {worst:.2g}", {"max_err": worst}


def ik_roundtrip(ctx: Context) -> tuple[str, dict]:
    fk = ctx.frames()
    tol = dict(fk.roundtrip_tol)
    Q = np.asarray(fk.sample_configurations(ctx.rng(5), ROUNDTRIP_N), float)
    targets = np.stack([fk.frame_positions(q) for q in Q])
    traj = fk.retarget_frames(targets)
    reached = np.asarray(fk.trajectory_frame_positions(traj), float)
    cols = [list(fk.frame_names).index(f) for f in fk.roundtrip_frames]
    err = np.linalg.norm(reached - targets, axis=-1)[:, cols]  # (T, F_roundtrip)
    q_back = _columns(traj, tuple(fk.joint_names))
    inside = np.all((q_back >= fk.lower - 1e-9) & (q_back <= fk.upper + 1e-9), axis=1)
    worst = err.max(axis=1)
    ok = int(np.sum((worst < tol["max"]) & inside))
    details = {
        "configurations": len(Q), "reached": ok, "rate": ok / len(Q), "err_mean_m": float(err.mean()),
        "err_max_m": float(err.max()), "tol_mean_m": tol["mean"], "tol_max_m": tol["max"], "outside_limits": int((~inside).sum()),
    }  # fmt: skip
    if not inside.all():
        raise CheckFailed(f"{int((~inside).sum())} retargeted configurations leave the joint limits", **details)
    if err.mean() > tol["mean"]:
        raise CheckFailed(f"mean frame error {err.mean():.4f} m > {tol['mean']} m", **details)
    if ok / len(Q) < ROUNDTRIP_RATE:
        raise CheckFailed(f"reached {ok}/{len(Q)} configurations within {tol['max']} m ({ok / len(Q):.0%})", **details)
    return (
        f"FK -> retarget -> FK on {len(Q)} configurations x {len(cols)} frames: mean {err.mean() * 1e3:.2f} mm, "
        f"max {err.max() * 1e3:.2f} mm (tol {tol['mean'] * 1e3:g} / {tol['max'] * 1e3:g} mm)",
        details,
    )


def unreachable_within_limits(ctx: Context) -> str:
    fk = ctx.frames()
    rng = ctx.rng(6)
    base = fk.frame_positions(fk.neutral())
    d = rng.normal(size=(6, *base.shape))
    targets = base + 5.0 * d / np.linalg.norm(d, axis=-1, keepdims=True)
    traj = fk.retarget_frames(targets)
    q = _columns(traj, tuple(fk.joint_names))
    if not np.isfinite(q).all():
        raise CheckFailed("q holds NaN or inf for targets 5 m away")
    out = np.argwhere((q < fk.lower - 1e-9) | (q > fk.upper + 1e-9))
    if len(out):
        f, j = out[0]
        first = f"frame {f} {fk.joint_names[j]}={q[f, j]:.4g} not in [{fk.lower[j]:.4g}, {fk.upper[j]:.4g}]"
        raise CheckFailed(f"{len(out)} joint values outside limits, first {first}")
    return "6 frames of targets 5 m from the neutral pose in random directions: q finite and within limits"


def typed_errors(ctx: Context) -> str:
    fk, p = ctx.frames(), ctx.plugin
    n = len(fk.joint_names)
    problems: list[str] = []
    expect_typed_error("frame_positions(NaN q)", lambda: fk.frame_positions(np.full(n, np.nan)), (), problems)
    expect_typed_error("frame_positions(inf q)", lambda: fk.frame_positions(np.full(n, np.inf)), (), problems)
    expect_typed_error(f"frame_positions(q of {n + 1} values)", lambda: fk.frame_positions(np.zeros(n + 1)), (), problems)
    expect_typed_error("frame_jacobians((n, 1) q)", lambda: fk.frame_jacobians(np.zeros((n, 1))), (), problems)
    expect_typed_error("frame_jacobians(NaN q)", lambda: fk.frame_jacobians(np.full(n, np.nan)), (), problems)
    expect_typed_error("retarget(an ndarray)", lambda: p.retarget(np.zeros((3, 21, 3))), (TypeError,), problems)
    if problems:
        raise CheckFailed("; ".join(problems), problems=problems)
    return "every bad input raised a typed error"


def trajectory_roundtrip(ctx: Context) -> str:
    from rwsdk.conformance.compare import differences
    from rwsdk.io.native import load_trajectory, save

    fk = ctx.frames()
    Q = np.asarray(fk.sample_configurations(ctx.rng(8), 8), float)
    traj = fk.retarget_frames(np.stack([fk.frame_positions(q) for q in Q]))
    path = save(traj, ctx.tmpdir / "trajectory_frames.npz")
    diff = differences(traj, load_trajectory(path), "RobotTrajectory")
    if diff:
        raise CheckFailed("reloaded trajectory differs: " + "; ".join(diff))
    return f"a retargeted trajectory ({traj.num_frames} frames, {len(traj.joint_names)} columns) reloads identical"
