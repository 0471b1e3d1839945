"""Isolated virtual environments for plugins whose libraries cannot live beside rwsdk's, built once and cached.

A plugin whose library needs other versions than rwsdk's stack (mediapipe needs numpy 1, lerobot Python 3.12 and
an older torch) runs it in a venv of its own and talks to it through files or pipes. This module builds that venv
from an :class:`EnvSpec`: what to install, which interpreters fit, how to check the result::

    spec = EnvSpec("mediapipe-0.10.21", (PipInstall(PINS),), check="import mediapipe; print(mediapipe.__version__)",
                   check_fields=("mediapipe",), pythons=((3, 11), (3, 12)))
    env = ensure_environment(spec)          # built on first call, found on the next ones
    subprocess.run([env.python, "-I", "worker.py", ...])

Where: ``<cache_dir>/<spec.name>-<key>``, ``cache_dir`` given or :func:`default_cache_dir`
(``$XDG_CACHE_HOME/rwsdk/envs`` or ``~/.cache/rwsdk/envs`` on Linux, ``~/Library/Caches/rwsdk/envs`` on macOS,
``%LOCALAPPDATA%/rwsdk/envs`` on Windows). The key (:func:`env_key`) hashes the sorted requirement lines, the
interpreter tag (``cp311``), the platform (``linux-x86_64``) and the spec's ``key_extra``, so a change of any of
them builds a new environment next to the old one.

How: ``<base python> -m venv DIR``; each :class:`PipInstall` as ``DIR/bin/python -m pip install`` (by default
``--no-deps --only-binary=:all:``: exactly the pinned wheels, from the index pip is configured with); then
``spec.check`` run by the new interpreter. Only then is the marker file ``rwsdk-env.json`` written (temp file +
rename) with the pins, the interpreter, what the check printed, the build time and the size on disk. A directory
without the marker is a half-made environment (an interrupted build) and is deleted and rebuilt. A lock file
beside it keeps two processes from building the same environment at once: the second waits and finds the first's.

Any failing step raises ``spec.error`` (:class:`rwsdk.errors.IsolatedEnvironmentError` or a subclass such as
:class:`rwsdk.errors.EstimatorEnvironmentError`) naming the directory, the step, the command, its exit status and
its last output lines.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rwsdk.errors import IsolatedEnvironmentError

MARKER = "rwsdk-env.json"
"""The file whose presence says an environment is complete."""
TAIL_LINES = 15
"""How many non-blank output lines of a failed command an error carries."""
PIP_TIMEOUT_S = 1800.0
_PROBE = (
    "import json, sys, sysconfig; print(json.dumps([sys.implementation.name, sys.version_info[:2], sysconfig.get_platform()]))"
)


@dataclass(frozen=True)
class PipInstall:
    """One ``pip install`` of an environment's build.

    Attributes:
        requirements: exact requirement lines (``"numpy==1.26.4"``).
        no_deps: pass ``--no-deps`` (install these and nothing else).
        only_binary: pass ``--only-binary=:all:`` (wheels only, never a source build).
    """

    requirements: tuple[str, ...]
    no_deps: bool = True
    only_binary: bool = True

    def command(self, python: str | os.PathLike) -> list[str]:
        """The pip command line run with the environment's ``python``."""
        flags = ["--no-deps"] * self.no_deps + ["--only-binary=:all:"] * self.only_binary
        return [str(python), "-m", "pip", "install", *flags, "--disable-pip-version-check", "--no-input", *self.requirements]


@dataclass(frozen=True)
class EnvSpec:
    """What an isolated environment holds and how it is checked.

    Attributes:
        name: directory prefix, ``"<library>-<version>"`` (``"mediapipe-0.10.21"``).
        installs: the pip installs, run in order (none: a bare venv, made without pip).
        check: Python source the new interpreter runs (``-I -c``) after the installs; it imports what the worker
            needs and prints whitespace-separated values (versions).
        check_fields: names of those values in the marker's record (``("mediapipe", "numpy")``).
        pythons: CPython ``(major, minor)`` versions the pins are for; empty: any CPython.
        python_note: why those versions, said when another interpreter is given (``"mediapipe 0.10.21 has wheels
            for them only"``).
        key_extra: further strings hashed into the key (a worker protocol version).
        error: the error class raised, :class:`~rwsdk.errors.IsolatedEnvironmentError` or a subclass.
    """

    name: str
    installs: tuple[PipInstall, ...]
    check: str = "pass"
    check_fields: tuple[str, ...] = ()
    pythons: tuple[tuple[int, int], ...] = ()
    python_note: str = ""
    key_extra: tuple[str, ...] = ()
    error: type[IsolatedEnvironmentError] = field(default=IsolatedEnvironmentError)

    @property
    def pins(self) -> tuple[str, ...]:
        """Every requirement line of every install, in order."""
        return tuple(r for step in self.installs for r in step.requirements)


@dataclass(frozen=True)
class IsolatedEnvironment:
    """A ready environment: its directory, interpreter and the marker's record (``pins``, ``python``,
    ``platform``, ``base_python``, the check's fields, ``build_seconds``, ``disk_bytes``, ``created``)."""

    path: Path
    python: Path
    record: dict[str, Any]


def default_cache_dir() -> Path:
    """The per-user cache folder of rwsdk environments (platformdirs-like, no dependency)."""
    if sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local")
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "rwsdk" / "envs"


def env_key(pins: tuple[str, ...], python_tag: str, platform_tag: str, extra: tuple[str, ...] = ()) -> str:
    """12 hex digits of SHA-256 over the sorted ``pins``, the interpreter tag (``cp311``), the platform and ``extra``."""
    return hashlib.sha256("\n".join([*sorted(pins), python_tag, platform_tag, *extra]).encode()).hexdigest()[:12]


def env_dir_name(spec: EnvSpec, python_tag: str, platform_tag: str) -> str:
    """Directory name of ``spec``'s environment for that interpreter and platform: ``<name>-<key>``."""
    return f"{spec.name}-{env_key(spec.pins, python_tag, platform_tag, spec.key_extra)}"


def env_python(env_dir: Path) -> Path:
    """The interpreter inside a venv directory."""
    return env_dir / ("Scripts/python.exe" if sys.platform == "win32" else "bin/python")


def output_tail(text: str, n: int = TAIL_LINES) -> str:
    """The last ``n`` non-blank lines of ``text``."""
    return "\n".join([ln for ln in text.splitlines() if ln.strip()][-n:])


def run_step(
    cmd: list[str],
    env_dir: Path,
    step: str,
    timeout: float = PIP_TIMEOUT_S,
    error: type[IsolatedEnvironmentError] = IsolatedEnvironmentError,
) -> str:
    """Run ``cmd`` (no stdin) and return its stdout; ``error`` naming ``step``, the command, its exit status and
    last lines when it cannot start, times out or exits non-zero."""
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL)
    except OSError as exc:
        raise error(env_dir, step, f"cannot run {cmd[0]}: {exc}", cmd) from None
    except subprocess.TimeoutExpired as exc:
        out = (exc.stdout or "") + (exc.stderr or "") if isinstance(exc.stdout, str) else ""
        raise error(env_dir, step, f"timed out after {timeout:g} s", cmd, None, output_tail(out)) from None
    if proc.returncode != 0:
        raise error(env_dir, step, "the command failed", cmd, proc.returncode, output_tail(proc.stdout + "\n" + proc.stderr))
    return proc.stdout


def probe_python(spec: EnvSpec, python: str | os.PathLike, where: Path) -> tuple[str, str]:
    """(``cp311``, platform) of an interpreter; ``spec.error`` when it is not a CPython of ``spec.pythons``."""
    impl, ver, plat = json.loads(run_step([str(python), "-I", "-c", _PROBE], where, "probe the base interpreter", 60, spec.error))
    if impl != "cpython" or (spec.pythons and tuple(ver) not in spec.pythons):
        shown = ", ".join(f"{a}.{b}" for a, b in spec.pythons) or "any version"
        note = f" ({spec.python_note})" if spec.python_note else ""
        raise spec.error(
            where,
            "probe the base interpreter",
            f"{python} is {impl} {ver[0]}.{ver[1]}; {spec.name} needs CPython {shown}{note}: "
            "pass base_python= an interpreter of one of those versions",
        )
    return f"cp{ver[0]}{ver[1]}", plat


def find_python(versions: tuple[tuple[int, int], ...]) -> str | None:
    """A CPython of one of ``versions`` (first match in that order): ``pythonX.Y`` on PATH, else in pyenv's
    versions folder (``$PYENV_ROOT`` or ``~/.pyenv``); None when there is none."""
    for major, minor in versions:
        found = shutil.which(f"python{major}.{minor}")
        if found and _is_version(found, (major, minor)):
            return found
        root = Path(os.environ.get("PYENV_ROOT") or Path.home() / ".pyenv") / "versions"
        for d in sorted(root.glob(f"{major}.{minor}.*"), reverse=True):
            exe = d / "bin" / f"python{major}.{minor}"
            if exe.is_file():
                return str(exe)
    return None


def _is_version(exe: str, version: tuple[int, int]) -> bool:
    try:
        out = subprocess.run([exe, "-I", "-c", _PROBE], capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return out.returncode == 0 and tuple(json.loads(out.stdout)[1]) == version


def ensure_environment(
    spec: EnvSpec, cache_dir: str | os.PathLike | None = None, base_python: str | os.PathLike | None = None
) -> IsolatedEnvironment:
    """``spec``'s ready environment, built first when it is missing or half-made.

    Args:
        spec: what the environment holds.
        cache_dir: folder holding rwsdk environments (default :func:`default_cache_dir`).
        base_python: interpreter the venv is made from (default ``sys.executable``).

    Raises:
        IsolatedEnvironmentError: ``spec.error``, naming the step that failed.
    """
    root = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    base = str(base_python or sys.executable)
    py_tag, plat = probe_python(spec, base, root)
    env_dir = root / env_dir_name(spec, py_tag, plat)
    ready = _read_marker(env_dir)
    if ready is not None:
        return ready
    root.mkdir(parents=True, exist_ok=True)
    with _Lock(root / f"{env_dir.name}.lock"):
        ready = _read_marker(env_dir)  # another process may have built it while we waited
        if ready is not None:
            return ready
        return _build(spec, env_dir, base, py_tag, plat)


def find_environment(
    spec: EnvSpec, cache_dir: str | os.PathLike | None = None, base_python: str | os.PathLike | None = None
) -> IsolatedEnvironment | None:
    """The environment :func:`ensure_environment` would return when it is already built, else None (never builds).

    Raises:
        IsolatedEnvironmentError: ``spec.error`` when the base interpreter does not fit ``spec.pythons``.
    """
    root = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    py_tag, plat = probe_python(spec, str(base_python or sys.executable), root)
    return _read_marker(root / env_dir_name(spec, py_tag, plat))


def _read_marker(env_dir: Path) -> IsolatedEnvironment | None:
    marker = env_dir / MARKER
    if not marker.is_file() or not env_python(env_dir).exists():
        return None
    try:
        record = json.loads(marker.read_text())
    except (OSError, ValueError):
        return None
    return IsolatedEnvironment(env_dir, env_python(env_dir), record)


def _build(spec: EnvSpec, env_dir: Path, base: str, py_tag: str, plat: str) -> IsolatedEnvironment:
    start = time.perf_counter()
    if env_dir.exists():  # no marker: an interrupted build
        shutil.rmtree(env_dir)
    venv = [base, "-m", "venv", *([] if spec.installs else ["--without-pip"]), str(env_dir)]
    run_step(venv, env_dir, "create the venv", 300, spec.error)
    py = env_python(env_dir)
    for install in spec.installs:
        run_step(install.command(py), env_dir, "pip install the pinned packages", PIP_TIMEOUT_S, spec.error)
    printed = run_step([str(py), "-I", "-c", spec.check], env_dir, "check the new environment's imports", 300, spec.error).split()
    record: dict[str, Any] = {"pins": list(spec.pins), "python": py_tag, "platform": plat, "base_python": base}
    record |= {name: printed[i] if i < len(printed) else None for i, name in enumerate(spec.check_fields)}
    record["build_seconds"] = round(time.perf_counter() - start, 1)
    record["disk_bytes"] = sum(f.stat().st_size for f in env_dir.rglob("*") if f.is_file() and not f.is_symlink())
    record["created"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    tmp = env_dir / f"{MARKER}.tmp{os.getpid()}"
    tmp.write_text(json.dumps(record, indent=1))
    os.replace(tmp, env_dir / MARKER)
    return IsolatedEnvironment(env_dir, py, record)


class _Lock:
    """An exclusive lock file (fcntl on POSIX; elsewhere none, the marker still guards half-made environments)."""

    def __init__(self, path: Path):
        self.path = path
        self._fh: Any = None

    def __enter__(self) -> _Lock:
        self._fh = open(self.path, "a+")  # held for the lock's lifetime
        try:
            import fcntl
        except ImportError:
            return self
        fcntl.flock(self._fh.fileno(), fcntl.LOCK_EX)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._fh is not None:
            self._fh.close()
