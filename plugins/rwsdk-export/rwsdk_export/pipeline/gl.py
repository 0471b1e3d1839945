"""The OpenGL backend a rendering run uses, chosen before mujoco is imported (``rwsdk run --gl``).

MuJoCo reads ``MUJOCO_GL`` once, when it is first imported, and its default (GLFW) needs a display: without one a
render aborts the process (rc 134, ``GLFWError``). ``choose_gl`` tries the candidates, each in a fresh child
process (a failed backend cannot then spoil this one): a forced backend alone; else the ``MUJOCO_GL`` the user set;
else GLFW when a display exists (``DISPLAY`` / ``WAYLAND_DISPLAY``), then EGL, then OSMesa. The first that renders a
frame is written to ``MUJOCO_GL`` (and ``PYOPENGL_PLATFORM`` for EGL and OSMesa), which the pool's
forked workers and a local Ray inherit.
"""

from __future__ import annotations

import os
import subprocess
import sys

from rwsdk.errors import ValidationError

BACKENDS = ("egl", "osmesa", "glfw")
# a real render (GLFW without a display still "makes" a context, with warnings only; the MjrContext then fails)
_PROBE = (
    "import mujoco\n"
    "m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\"0.1\"/></worldbody></mujoco>')\n"
    "d = mujoco.MjData(m)\nmujoco.mj_forward(m, d)\nr = mujoco.Renderer(m, 16, 16)\nr.update_scene(d)\nr.render()\nr.close()\n"
)


def _env(backend: str) -> dict[str, str]:
    env = {**os.environ, "MUJOCO_GL": backend}
    env.pop("PYOPENGL_PLATFORM", None)
    if backend in ("egl", "osmesa"):
        env["PYOPENGL_PLATFORM"] = backend
    return env


def probe(backend: str, timeout: float = 60.0) -> str | None:
    """None when ``backend`` renders a frame of a one-sphere MuJoCo scene in a child process, else why not (one line)."""
    try:
        proc = subprocess.run(
            [sys.executable, "-c", _PROBE], env=_env(backend), capture_output=True, text=True, timeout=timeout,
            stdin=subprocess.DEVNULL,
        )  # fmt: skip
    except subprocess.TimeoutExpired:
        return f"no context within {timeout:g} s"
    if proc.returncode == 0:
        return None
    lines = [ln for ln in (proc.stderr or proc.stdout).splitlines() if ln.strip()]
    return (lines[-1].strip() if lines else "") + f" (exit {proc.returncode})"


def candidates(requested: str | None = None) -> list[str]:
    """The backends :func:`choose_gl` tries, in order."""
    if requested is not None:
        return [requested]
    given = os.environ.get("MUJOCO_GL")
    if given:
        return [given]
    display = bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return (["glfw"] if display else []) + ["egl", "osmesa"]


def choose_gl(requested: str | None = None) -> str:
    """Pick (and set) the OpenGL backend of this process; returns its name.

    Raises:
        ValidationError: ``requested`` is not one of :data:`BACKENDS`; mujoco was already imported with another
            backend; no candidate works here (each one's reason is listed).
    """
    if requested is not None and requested not in BACKENDS:
        raise ValidationError("gl", f"one of {list(BACKENDS)}", repr(requested))
    current = os.environ.get("MUJOCO_GL")
    if "mujoco" in sys.modules:  # the backend is fixed for this process
        have = current or "glfw"
        if requested is not None and requested != have:
            raise ValidationError("gl", f"{requested!r} chosen before mujoco is imported", f"mujoco imported with {have!r}")
        return have
    tried = []
    for backend in candidates(requested):
        why = probe(backend)
        if why is None:
            os.environ.update({k: v for k, v in _env(backend).items() if k in ("MUJOCO_GL", "PYOPENGL_PLATFORM")})
            if backend == "glfw":
                os.environ.pop("PYOPENGL_PLATFORM", None)
            return backend
        tried.append(f"{backend}: {why}")
    raise ValidationError(
        "gl",
        "an OpenGL backend that makes an offscreen MuJoCo context here (--gl egl | osmesa | glfw; EGL and OSMesa "
        "need the libEGL / libOSMesa libraries, GLFW a display)",
        "; ".join(tried),
    )
