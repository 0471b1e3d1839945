"""Shared helpers of the rwsdk-mujoco tests (cached demos, trajectories and the simulator)."""

from __future__ import annotations

import functools
from typing import Any

import rwsdk


@functools.cache
def demo(seed: int = 0) -> Any:
    """Generated pick-and-place demo ``seed``, canonical frame."""
    return rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=seed))[0]


@functools.cache
def trajectory(arm: str, seed: int = 0) -> Any:
    """``demo(seed)`` retargeted to ``arm``."""
    return rwsdk.retarget(demo(seed), arm)


@functools.cache
def embodiment(arm: str) -> Any:
    return rwsdk.get_embodiment(arm)


def simulator() -> Any:
    """A fresh MuJoCo simulator plugin from the registry (its entry point)."""
    from rwsdk.plugins.registry import Registry

    return Registry().get("simulator", "mujoco")
