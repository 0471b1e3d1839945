"""Create (once) and find the isolated virtual environment the MediaPipe worker runs in.

The environment is an :class:`rwsdk.plugins.isolated_env.EnvSpec` (:func:`spec`) built by rwsdk's isolated-environment
helper: ``<cache_dir>/mediapipe-0.10.21-<key>`` with ``cache_dir`` given explicitly or, by default,
:func:`default_cache_dir` (``$XDG_CACHE_HOME/rwsdk/envs`` or ``~/.cache/rwsdk/envs`` on Linux,
``~/Library/Caches/rwsdk/envs`` on macOS, ``%LOCALAPPDATA%/rwsdk/envs`` on Windows). The key hashes the pins
(:mod:`rwsdk_mediapipe.pins`), the interpreter, the platform and the worker protocol, so a change of any of them
builds a new environment next to the old one.

How: ``<python> -m venv DIR``, then ``DIR/bin/python -m pip install --no-deps --only-binary=:all: <pins>`` from the
package index pip is configured with, then an import check of ``mediapipe.solutions.hands``. Only then is the marker
file ``rwsdk-env.json`` written (atomically). A directory without the marker is a half-made environment (an
interrupted build) and is deleted and rebuilt. A lock file keeps two processes from building it at once.

Any failing step raises :class:`rwsdk.errors.EstimatorEnvironmentError` (an
:class:`rwsdk.errors.IsolatedEnvironmentError`) naming the step, the command, its exit status and its last lines.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from rwsdk.errors import EstimatorEnvironmentError
from rwsdk.plugins import isolated_env
from rwsdk.plugins.isolated_env import MARKER, TAIL_LINES, EnvSpec, IsolatedEnvironment, PipInstall, default_cache_dir, env_python
from rwsdk_mediapipe.pins import KEY_EXTRA, MEDIAPIPE_VERSION, PINS, SUPPORTED_PYTHONS

__all__ = [
    "MARKER",
    "TAIL_LINES",
    "IsolatedEnvironment",
    "default_cache_dir",
    "ensure_environment",
    "env_python",
    "find_environment",
    "probe_python",
    "spec",
]

_CHECK = (
    "import mediapipe, numpy, cv2; from mediapipe.python.solutions import hands; print(mediapipe.__version__, numpy.__version__)"
)


def spec(pins: tuple[str, ...] = PINS) -> EnvSpec:
    """The environment of ``pins`` (default :data:`rwsdk_mediapipe.pins.PINS`): one ``--no-deps`` wheel install,
    checked by importing the hand solution; errors are :class:`~rwsdk.errors.EstimatorEnvironmentError`."""
    return EnvSpec(
        name=f"mediapipe-{MEDIAPIPE_VERSION}",
        installs=(PipInstall(tuple(pins)),),
        check=_CHECK,
        check_fields=("mediapipe", "numpy"),
        pythons=SUPPORTED_PYTHONS,
        python_note=f"mediapipe {MEDIAPIPE_VERSION} has wheels for those only",
        key_extra=KEY_EXTRA,
        error=EstimatorEnvironmentError,
    )


def probe_python(python: str | os.PathLike, env_dir: Path) -> tuple[str, str]:
    """(``cp311``, platform) of an interpreter; EstimatorEnvironmentError when mediapipe has no wheel for it."""
    return isolated_env.probe_python(spec(), python, env_dir)


def ensure_environment(
    cache_dir: str | os.PathLike | None = None, base_python: str | os.PathLike | None = None, pins: tuple[str, ...] = PINS
) -> IsolatedEnvironment:
    """The ready environment, built first if it is missing or half-made.

    Args:
        cache_dir: directory holding rwsdk environments (default :func:`default_cache_dir`).
        base_python: interpreter the venv is made from (default ``sys.executable``).
        pins: exact requirement lines (default :data:`rwsdk_mediapipe.pins.PINS`).
    """
    return isolated_env.ensure_environment(spec(pins), cache_dir, base_python or sys.executable)


def find_environment(
    cache_dir: str | os.PathLike | None = None, base_python: str | os.PathLike | None = None, pins: tuple[str, ...] = PINS
) -> IsolatedEnvironment | None:
    """The environment :func:`ensure_environment` would return when it is already built, else None (never builds).

    Raises:
        EstimatorEnvironmentError: the base interpreter has no mediapipe wheels.
    """
    return isolated_env.find_environment(spec(pins), cache_dir, base_python or sys.executable)
