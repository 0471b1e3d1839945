"""Simulator checks: deterministic replay, state save/restore, FK agreement with the embodiment."""

from __future__ import annotations

from typing import Any

import numpy as np

from rwsdk.conformance.compare import differences
from rwsdk.conformance.context import Context
from rwsdk.conformance.fixtures import grasp_from_poses
from rwsdk.conformance.registry import CheckFailed, CheckSkipped, check

EMBODIMENT_CANDIDATES = ("panda", "ur5e", "iiwa7", "xarm7")


def _setup(ctx: Context) -> tuple[Any, Any]:
    if "sim_setup" in ctx.cache:
        return ctx.cache["sim_setup"]
    names = ctx.registry.names("embodiment")
    name = next((n for n in EMBODIMENT_CANDIDATES if n in names), None)
    if name is None:
        raise CheckSkipped(f"no embodiment to replay with: install one of {', '.join(EMBODIMENT_CANDIDATES)}")
    emb = ctx.registry.get("embodiment", name)
    m = emb.model
    poses = m.fk_batch(np.linspace(m.neutral(), np.clip(m.neutral() + 0.2, m.lower, m.upper), 10))
    ctx.cache["sim_setup"] = (emb, emb.retarget_actions(grasp_from_poses(poses)))
    return ctx.cache["sim_setup"]


@check("simulator.deterministic", "simulator")
def deterministic(ctx: Context) -> str:
    """Replaying the same trajectory twice gives identical results (measured run times excepted)."""
    emb, traj = _setup(ctx)
    a, b = ctx.plugin.replay(emb, traj), ctx.plugin.replay(emb, traj)
    diff = differences(a, b, "replay", ignore_timing=True)
    if diff:
        raise CheckFailed("two replays differ: " + "; ".join(diff))
    return f"{traj.num_frames} frames replayed twice identically with {emb.name}"


def _backwards(traj: Any) -> Any:
    """``traj`` played backwards (same timestamps): it ends where ``traj`` starts, so its end state differs."""
    import dataclasses

    return dataclasses.replace(traj, q=np.ascontiguousarray(np.asarray(traj.q)[::-1]))


@check("simulator.state_restore", "simulator", requires=("state",))
def state_restore(ctx: Context) -> str:
    """set_state(s0) restores a state s0 of get_state() after another replay has changed it, exactly.

    The change is a replay of the same trajectory played backwards (it ends where the first starts): a
    replay of the same trajectory would end in s0 again in a deterministic simulator, so a set_state that
    does nothing would pass.
    """
    emb, traj = _setup(ctx)
    ctx.plugin.replay(emb, traj)
    s0 = np.array(ctx.plugin.get_state(), copy=True)
    ctx.plugin.replay(emb, _backwards(traj))
    moved = np.array(ctx.plugin.get_state(), copy=True)
    if not differences(s0, moved, "state"):
        raise CheckFailed(
            "get_state() is the same after replaying the trajectory backwards (it ends elsewhere): "
            "the state does not follow the simulation, so restoring it cannot be checked"
        )
    ctx.plugin.set_state(s0)
    diff = differences(s0, ctx.plugin.get_state(), "state")
    if diff:
        raise CheckFailed("restored state differs: " + "; ".join(diff))
    changed = f"{int(np.count_nonzero(s0 != moved))} values" if s0.shape == moved.shape else "its shape"
    return f"a replay backwards changed the state ({changed}); set_state restored it exactly"


@check("simulator.fk_agreement", "simulator", requires=("fk",))
def fk_agreement(ctx: Context) -> str:
    """tcp_pose(embodiment, q) in the simulator equals the embodiment's FK (1e-6 m / rad)."""
    from rwsdk.conventions import pose_errors

    emb, traj = _setup(ctx)
    m = emb.model
    worst = 0.0
    for q in traj.q[:, : m.nq]:
        worst = max(worst, *map(float, pose_errors(np.asarray(ctx.plugin.tcp_pose(emb, q)), m.fk(q))))
    if worst > 1e-6:
        raise CheckFailed(f"simulator TCP differs from the embodiment's FK by {worst:.3g}")
    return f"max err {worst:.2g}"
