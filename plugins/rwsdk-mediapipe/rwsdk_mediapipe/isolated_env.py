"""Create (once) and find the isolated virtual environment the MediaPipe worker runs in.

Where: ``<cache_dir>/mediapipe-0.10.21-<key>`` with ``cache_dir`` given explicitly or, by default,
:func:`default_cache_dir` (``$XDG_CACHE_HOME/rwsdk/envs`` or ``~/.cache/rwsdk/envs`` on Linux,
``~/Library/Caches/rwsdk/envs`` on macOS, ``%LOCALAPPDATA%/rwsdk/envs`` on Windows). The key hashes
the pins (:mod:`rwsdk_mediapipe.pins`), the interpreter and the platform, so a change of any of them
builds a new environment next to the old one.

How: ``<python> -m venv DIR``, then ``DIR/bin/python -m pip install --no-deps --only-binary=:all:
<pins>`` from the package index pip is configured with, then an import check. Only then is the
marker file ``rwsdk-env.json`` written (atomically: temp file + rename). A directory without the
marker is a half-made environment (an interrupted build) and is deleted and rebuilt. A lock file
keeps two processes from building the same environment at once.

Any failing step raises :class:`rwsdk.errors.EstimatorEnvironmentError` naming the step, the
command, its exit status and its last output lines.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from rwsdk.errors import EstimatorEnvironmentError
from rwsdk_mediapipe.pins import MEDIAPIPE_VERSION, PINS, SUPPORTED_PYTHONS, env_name

MARKER = "rwsdk-env.json"
TAIL_LINES = 15
PIP_TIMEOUT_S = 1800
_PROBE = (
    "import json, sys, sysconfig; print(json.dumps([sys.implementation.name, sys.version_info[:2], sysconfig.get_platform()]))"
)
_CHECK = (
    "import mediapipe, numpy, cv2; from mediapipe.python.solutions import hands; print(mediapipe.__version__, numpy.__version__)"
)


@dataclass(frozen=True)
class IsolatedEnvironment:
    """A ready environment: its directory, interpreter and the marker's record."""

    path: Path
    python: Path
    record: dict


def default_cache_dir() -> Path:
    """The per-user cache directory for rwsdk environments (platformdirs-like, no dependency)."""
    if sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local")
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "rwsdk" / "envs"


def _tail(text: str, n: int = TAIL_LINES) -> str:
    lines = [ln for ln in text.splitlines() if ln.strip()]
    return "\n".join(lines[-n:])


def _run(cmd: list[str], env_dir: Path, step: str, timeout: float = PIP_TIMEOUT_S) -> str:
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL)
    except FileNotFoundError as exc:
        raise EstimatorEnvironmentError(env_dir, step, f"cannot run {cmd[0]}: {exc}", cmd) from None
    except subprocess.TimeoutExpired as exc:
        out = (exc.stdout or "") + (exc.stderr or "") if isinstance(exc.stdout, str) else ""
        raise EstimatorEnvironmentError(env_dir, step, f"timed out after {timeout:g} s", cmd, None, _tail(out)) from None
    if proc.returncode != 0:
        raise EstimatorEnvironmentError(
            env_dir, step, "the command failed", cmd, proc.returncode, _tail(proc.stdout + "\n" + proc.stderr)
        )
    return proc.stdout


def env_python(env_dir: Path) -> Path:
    """The interpreter inside a venv directory."""
    return env_dir / ("Scripts/python.exe" if sys.platform == "win32" else "bin/python")


def probe_python(python: str | os.PathLike, env_dir: Path) -> tuple[str, str]:
    """(``cp311``, platform) of an interpreter; EstimatorEnvironmentError when mediapipe has no wheel for it."""
    impl, ver, plat = json.loads(_run([str(python), "-I", "-c", _PROBE], env_dir, "probe the base interpreter", 60))
    if impl != "cpython" or tuple(ver) not in SUPPORTED_PYTHONS:
        shown = ", ".join(f"{a}.{b}" for a, b in SUPPORTED_PYTHONS)
        raise EstimatorEnvironmentError(
            env_dir,
            "probe the base interpreter",
            f"{python} is {impl} {ver[0]}.{ver[1]}; mediapipe {MEDIAPIPE_VERSION} has wheels for CPython {shown} only: "
            "pass base_python= an interpreter of one of those versions",
        )
    return f"cp{ver[0]}{ver[1]}", plat


def ensure_environment(
    cache_dir: str | os.PathLike | None = None, base_python: str | os.PathLike | None = None, pins: tuple[str, ...] = PINS
) -> IsolatedEnvironment:
    """The ready environment, built first if it is missing or half-made.

    Args:
        cache_dir: directory holding rwsdk environments (default :func:`default_cache_dir`).
        base_python: interpreter the venv is made from (default ``sys.executable``).
        pins: exact requirement lines (default :data:`rwsdk_mediapipe.pins.PINS`).
    """
    root = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    base = str(base_python or sys.executable)
    py_tag, plat = probe_python(base, root)
    env_dir = root / env_name(py_tag, plat, pins)
    ready = _read_marker(env_dir)
    if ready is not None:
        return ready
    root.mkdir(parents=True, exist_ok=True)
    with _Lock(root / f"{env_dir.name}.lock", env_dir):
        ready = _read_marker(env_dir)  # another process may have built it while we waited
        if ready is not None:
            return ready
        return _build(env_dir, base, py_tag, plat, pins)


def find_environment(
    cache_dir: str | os.PathLike | None = None, base_python: str | os.PathLike | None = None, pins: tuple[str, ...] = PINS
) -> IsolatedEnvironment | None:
    """The environment :func:`ensure_environment` would return when it is already built, else None (never builds).

    Raises:
        EstimatorEnvironmentError: the base interpreter has no mediapipe wheels.
    """
    root = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    py_tag, plat = probe_python(str(base_python or sys.executable), root)
    return _read_marker(root / env_name(py_tag, plat, pins))


def _read_marker(env_dir: Path) -> IsolatedEnvironment | None:
    marker = env_dir / MARKER
    if not marker.is_file() or not env_python(env_dir).exists():
        return None
    try:
        record = json.loads(marker.read_text())
    except (OSError, ValueError):
        return None
    return IsolatedEnvironment(env_dir, env_python(env_dir), record)


def _build(env_dir: Path, base: str, py_tag: str, plat: str, pins: tuple[str, ...]) -> IsolatedEnvironment:
    start = time.perf_counter()
    if env_dir.exists():  # no marker: an interrupted build
        shutil.rmtree(env_dir)
    _run([base, "-m", "venv", str(env_dir)], env_dir, "create the venv", 300)
    py = str(env_python(env_dir))
    pip = [py, "-m", "pip", "install", "--no-deps", "--only-binary=:all:", "--disable-pip-version-check", "--no-input"]
    _run(pip + list(pins), env_dir, "pip install the pinned packages")
    versions = _run([py, "-I", "-c", _CHECK], env_dir, "import mediapipe in the new environment", 300).split()
    record = {
        "pins": list(pins),
        "python": py_tag,
        "platform": plat,
        "base_python": base,
        "mediapipe": versions[0] if versions else None,
        "numpy": versions[1] if len(versions) > 1 else None,
        "build_seconds": round(time.perf_counter() - start, 1),
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    tmp = env_dir / (MARKER + ".tmp")
    tmp.write_text(json.dumps(record, indent=1))
    os.replace(tmp, env_dir / MARKER)
    return IsolatedEnvironment(env_dir, Path(py), record)


class _Lock:
    """An exclusive lock file (fcntl on POSIX; best effort elsewhere)."""

    def __init__(self, path: Path, env_dir: Path):
        self.path = path
        self.env_dir = env_dir
        self._fh = None

    def __enter__(self) -> _Lock:
        self._fh = open(self.path, "a+")  # held for the lock's lifetime
        try:
            import fcntl
        except ImportError:  # Windows: no advisory lock; the marker still guards half-made envs
            return self
        fcntl.flock(self._fh.fileno(), fcntl.LOCK_EX)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._fh is not None:
            self._fh.close()
