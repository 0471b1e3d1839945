"""Inputs the checks build: a canonical synthetic demo, grasp actions from poses, random configurations."""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from rwsdk.core.grasp import GraspAction


@functools.lru_cache(maxsize=2)
def canonical_demo(seed: int = 0) -> Any:
    """The bundled synthetic pick-and-place demo (seed ``seed``), expressed in the canonical frame."""
    from rwsdk.canonical import canonicalize
    from rwsdk.synthetic import generate_pick_and_place

    canon, _ = canonicalize(generate_pick_and_place(seed))
    return canon


def world_demo(seed: int = 0) -> Any:
    """The same synthetic demo in the world frame."""
    from rwsdk.synthetic import generate_pick_and_place

    return generate_pick_and_place(seed)


def grasp_from_poses(
    poses: np.ndarray, closure: np.ndarray | None = None, valid: np.ndarray | None = None, dt: float = 1 / 30
) -> GraspAction:
    """A canonical-frame GraspAction with TCP poses (T, 4, 4), closure (T,) in [0, 1] (default 0.5)."""
    n = len(poses)
    g = np.full(n, 0.5) if closure is None else closure
    return GraspAction(side="right", timestamps=np.arange(n) * dt, ee_poses=poses, closure=g, valid=valid, frame="canonical")


def random_configurations(
    model: Any, rng: np.random.Generator, n: int, margin: float = 0.05, collision_free: bool = True
) -> np.ndarray:
    """(n, nq) configurations uniform inside the limits shrunk by ``margin`` of each range; self-colliding ones resampled.

    Continuous joints (``model.sampling_bounds()``, when the model has it) are sampled over one turn [-pi, pi].
    """
    bounds = model.sampling_bounds() if callable(getattr(model, "sampling_bounds", None)) else (model.lower, model.upper)
    lo, hi = (np.asarray(b, float) for b in bounds)
    span = hi - lo
    out: list[np.ndarray] = []
    tries = 0
    while len(out) < n and tries < 50 * n:
        tries += 1
        q = rng.uniform(lo + margin * span, hi - margin * span)
        if collision_free and model.self_collision(q):
            continue
        out.append(q)
    return np.array(out)


def arm_columns(traj: Any, joint_names: tuple[str, ...]) -> np.ndarray:
    """(T, n) the columns of ``traj.q`` of ``joint_names`` (the kinematic model's joints), by name."""
    idx = [list(traj.joint_names).index(j) for j in joint_names]
    return np.asarray(traj.q)[:, idx]
