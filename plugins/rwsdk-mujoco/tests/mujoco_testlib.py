"""Shared helpers of the rwsdk-mujoco tests (cached demos, trajectories, the simulator, `rwsdk render` in a
fresh process)."""

from __future__ import annotations

import functools
import os
import subprocess
import sys
from typing import Any

import pytest

import rwsdk

RENDER_SCRIPT = """
import argparse, sys
from rwsdk.cli import render
p = argparse.ArgumentParser(prog="rwsdk")
render.register(p.add_subparsers(dest="command"))
a = p.parse_args(sys.argv[1:])
sys.exit(a.func(a))
"""


def render_in_subprocess(argv: list[str]) -> subprocess.CompletedProcess[str]:
    """Run ``rwsdk render ARGV`` in a fresh process (MuJoCo reads MUJOCO_GL once, when it is first imported);
    skips the test where offscreen OpenGL is unavailable, fails it on any other error."""
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    proc = subprocess.run(
        [sys.executable, "-c", RENDER_SCRIPT, "render", *argv], capture_output=True, text=True, env=env, timeout=300
    )
    if proc.returncode != 0 and ("EGL" in proc.stderr or "OpenGL" in proc.stderr):
        pytest.skip(f"offscreen OpenGL unavailable here: {proc.stderr.strip().splitlines()[-1]}")
    assert proc.returncode == 0, proc.stderr
    return proc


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
