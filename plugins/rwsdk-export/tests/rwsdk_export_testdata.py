"""Rendered panda episodes shared by the exporter tests (replayed once per test process; replay is the slow part)."""

from __future__ import annotations

import functools
import os

import pytest


@functools.lru_cache(maxsize=1)
def rendered_episodes() -> tuple:
    """Two real episodes: pick-and-place demos (seeds 0, 1) retargeted to panda, replayed in MuJoCo with a
    64 x 48 ``third_person`` camera. Needs MUJOCO_GL=egl/osmesa set before mujoco is imported."""
    from rwsdk_export import Episode
    from rwsdk_export.render import replay_with_frames

    import rwsdk

    if os.environ.get("MUJOCO_GL") not in ("egl", "osmesa"):
        pytest.skip(
            f"offscreen rendering needs MUJOCO_GL=egl/osmesa before mujoco is imported; it is {os.environ.get('MUJOCO_GL')!r}"
        )
    sim = rwsdk.get_plugin("simulator", "mujoco")
    emb = rwsdk.get_embodiment("panda")
    eps = []
    for seed in (0, 1):
        demo = rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=seed))[0]
        traj = rwsdk.retarget(demo, emb)
        rep, frames = replay_with_frames(sim, emb, traj, demo, cameras=("third_person",), width=64, height=48)
        eps.append(Episode(f"seed{seed}__panda", demo, traj, rep.to_dict(), frames))
    return tuple(eps)
