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


GL_PROBE = """
import mujoco
model = mujoco.MjModel.from_xml_string("<mujoco/>")
renderer = mujoco.Renderer(model, 8, 8)  # creates the offscreen OpenGL context, nothing else
renderer.update_scene(mujoco.MjData(model))
renderer.render()
renderer.close()
"""


@functools.cache
def offscreen_gl_missing(backend: str) -> str | None:
    """Why MuJoCo cannot open an offscreen OpenGL context with ``backend`` (``egl`` / ``osmesa``) here, or None
    when it can: an 8 x 8 render of an empty model in a fresh process, set up as ``rwsdk render --gl`` does."""
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"} | {"MUJOCO_GL": backend}
    if backend == "osmesa":
        env.setdefault("PYOPENGL_PLATFORM", "osmesa")
    proc = subprocess.run([sys.executable, "-c", GL_PROBE], capture_output=True, text=True, env=env, timeout=120)
    if proc.returncode == 0:
        return None
    lines = proc.stderr.strip().splitlines()
    return lines[-1] if lines else f"exit status {proc.returncode}"


def render_in_subprocess(argv: list[str]) -> subprocess.CompletedProcess[str]:
    """Run ``rwsdk render ARGV`` in a fresh process (MuJoCo reads MUJOCO_GL once, when it is first imported).

    Skips the test only where a separate probe finds that MuJoCo cannot open an offscreen OpenGL context with the
    backend asked (``--gl``, default egl); where it can, any failure of the render fails the test, whatever its
    stderr says (a crash mentioning OpenGL included)."""
    backend = argv[argv.index("--gl") + 1] if "--gl" in argv else "egl"
    missing = offscreen_gl_missing(backend)
    if missing is not None:
        pytest.skip(f"offscreen OpenGL ({backend}) unavailable here: {missing}")
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    proc = subprocess.run(
        [sys.executable, "-c", RENDER_SCRIPT, "render", *argv], capture_output=True, text=True, env=env, timeout=300
    )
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
