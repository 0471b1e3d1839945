"""Checks every plugin kind must pass: a well-formed declaration, pickling, a reported performance budget."""

from __future__ import annotations

import pickle
import time
from typing import Any

import numpy as np

from rwsdk.conformance.context import Context
from rwsdk.conformance.registry import CheckFailed, check


@check("common.declaration", "*")
def declaration(ctx: Context) -> str:
    """The plugin's conformance declaration is well formed (known keys, capabilities and check ids)."""
    problems = ctx.cache.get("declaration_problems", [])
    if problems:
        raise CheckFailed("; ".join(problems), problems=problems)
    how = "declared" if ctx.declaration.declared else "detected (none declared)"
    return f"capabilities {how}: {', '.join(ctx.declaration.capabilities) or 'none'}"


def _same_behaviour(ctx: Context, a: Any, b: Any) -> None:
    if getattr(a, "name", None) != getattr(b, "name", None):
        raise CheckFailed(f"unpickled plugin has name {getattr(b, 'name', None)!r}, expected {a.name!r}")
    if ctx.kind == "embodiment" and a.info() != b.info():
        raise CheckFailed("unpickled embodiment's info() differs from the original's")
    if ctx.kind == "embodiment" and "kinematics" in ctx.declaration.capabilities:
        m1, m2 = ctx.model(), b.model
        q = np.clip(m1.neutral() + 0.1, m1.lower, m1.upper)
        if not np.allclose(m1.fk(q), m2.fk(q), atol=1e-12):
            raise CheckFailed("unpickled embodiment's FK differs from the original's")
    elif ctx.kind == "embodiment" and "frame_kinematics" in ctx.declaration.capabilities:
        f1, f2 = ctx.frames(), b.conformance_kinematics()
        q = np.clip(f1.neutral() + 0.1, f1.lower, f1.upper)
        if not np.allclose(f1.frame_positions(q), f2.frame_positions(q), atol=1e-12):
            raise CheckFailed("unpickled embodiment's frame kinematics differ from the original's")
    if ctx.kind == "reader" and a.describe() != b.describe():
        raise CheckFailed("unpickled reader's describe() differs from the original's")


@check("common.pickle", "*")
def pickling(ctx: Context) -> str:
    """The plugin (as used, e.g. with its model loaded) pickles and unpickles to an equivalent object (process pools)."""
    if ctx.kind == "embodiment" and "kinematics" in ctx.declaration.capabilities:
        ctx.model()
    elif ctx.kind == "embodiment" and "frame_kinematics" in ctx.declaration.capabilities:
        ctx.frames()
    try:
        blob = pickle.dumps(ctx.plugin)
        other = pickle.loads(blob)
    except Exception as exc:
        raise CheckFailed(f"pickling failed: {type(exc).__name__}: {exc}") from exc
    _same_behaviour(ctx, ctx.plugin, other)
    return f"{len(blob)} bytes"


def _measure(ctx: Context) -> dict[str, float]:
    from rwsdk.conformance import fixtures

    p, caps, out = ctx.plugin, ctx.declaration.capabilities, {}
    if ctx.kind == "embodiment" and "kinematics" in caps:
        m = ctx.model()
        Q = fixtures.random_configurations(m, ctx.rng(7), 20, collision_free=False)
        t0 = time.perf_counter()
        for q in Q:
            m.fk(q)
        out["fk_ms"] = 1e3 * (time.perf_counter() - t0) / len(Q)
        if "ik" in caps:
            poses = m.fk_batch(np.linspace(m.neutral(), Q[0], 10))
            t0 = time.perf_counter()
            p.retarget_actions(fixtures.grasp_from_poses(poses))
            out["retarget_ms_per_frame"] = 1e3 * (time.perf_counter() - t0) / 10
    elif ctx.kind == "embodiment" and "frame_kinematics" in caps:
        fk = ctx.frames()
        Q = np.random.default_rng([ctx.seed, 7]).uniform(fk.lower, fk.upper, (20, len(fk.lower)))
        fk.frame_positions(Q[0])  # compiled / warmed up once, as in use
        t0 = time.perf_counter()
        for q in Q:
            fk.frame_positions(q)
        out["fk_ms"] = 1e3 * (time.perf_counter() - t0) / len(Q)
        targets = np.stack([fk.frame_positions(q) for q in fk.sample_configurations(ctx.rng(7), 10)])
        t0 = time.perf_counter()
        fk.retarget_frames(targets)
        out["retarget_ms_per_frame"] = 1e3 * (time.perf_counter() - t0) / 10
    elif ctx.kind == "reader" and ctx.declaration.samples:
        t0 = time.perf_counter()
        for s in ctx.declaration.samples:
            p.read(s.path)
        out["read_s"] = (time.perf_counter() - t0) / len(ctx.declaration.samples)
    elif ctx.kind == "estimator" and "demo_input" in caps:
        demo = fixtures.canonical_demo(ctx.seed)
        t0 = time.perf_counter()
        p.estimate(demo)
        out["estimate_s"] = time.perf_counter() - t0
    elif ctx.kind == "simulator" and ctx.registry is not None:
        from rwsdk.conformance.checks_simulator import _setup

        emb, traj = _setup(ctx)
        t0 = time.perf_counter()
        p.replay(emb, traj)
        out["replay_s"] = time.perf_counter() - t0
    return out


@check("common.performance", "*")
def performance(ctx: Context) -> tuple[str, dict[str, float]]:
    """Measured speed of the plugin's main operation, reported; compared with its budget only when enforcement is asked."""
    measured = _measure(ctx)
    if not measured:
        return "nothing to measure for this plugin's capabilities", {}
    text = ", ".join(f"{k}={v:.3g} (budget {ctx.budget(k):g})" for k, v in measured.items())
    over = {k: v for k, v in measured.items() if v > ctx.budget(k)}
    if ctx.enforce_budget and over:
        raise CheckFailed("over budget: " + ", ".join(f"{k}={v:.3g} > {ctx.budget(k):g}" for k, v in over.items()), **measured)
    suffix = "" if ctx.enforce_budget else " (not enforced)"
    return text + suffix, measured
