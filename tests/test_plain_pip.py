"""A user's install: plain ``pip install`` of the distributions (declared dependencies, no setup.sh, no lock).

A fresh virtual environment gets the core and every distribution under ``plugins/`` and ``embodiments/`` from
a copy of this source tree, in one ``pip install`` that resolves their declared dependencies from the package
index pip is configured with. Then ``rwsdk models fetch`` (robosuite, gymnasium-robotics) and ``rwsdk demo``
must succeed for every arm. The environment is cached under ``~/.cache/rwsdk/plain-pip/<key>``, the key
hashing every ``pyproject.toml``, this file and the interpreter: a change of a declared dependency builds a fresh one
(resolved with dependencies); otherwise the cached one gets this tree's distributions reinstalled over it
(``--no-deps --force-reinstall --no-build-isolation``: the set they declare is what the cached environment was
resolved from, and setuptools is in it, so no index is needed) and
``pip check`` confirms every declared requirement is met. Skipped, with pip's words, only when pip cannot
reach an index to build the environment.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MARKER = "rwsdk-plain-pip.json"
ROOT_EXTRAS = "[models,plot]"  # what `rwsdk demo` needs beyond the core: model wheels, trajectories.png (matplotlib)
ARMS = ("iiwa7", "kinova_gen3", "panda", "sawyer", "so100", "ur5e", "xarm7")
SKIP_PARTS = {".git", ".venv", "__pycache__", "build", "dist", ".pytest_cache", ".ruff_cache", ".hypothesis"}

pytestmark = pytest.mark.timeout(1500)


def distributions() -> list[Path]:
    """The root and every folder under plugins/ and embodiments/ with a pyproject.toml."""
    return [ROOT, *sorted(p.parent for p in [*ROOT.glob("plugins/*/pyproject.toml"), *ROOT.glob("embodiments/*/pyproject.toml")])]


def env_key() -> str:
    """Hash of every pyproject.toml (path and content), of this file (how the environment is built) and of the interpreter."""
    h = hashlib.sha256(f"{sys.version}|{sys.platform}|{sys.implementation.name}".encode())
    h.update(Path(__file__).read_bytes())
    for d in distributions():
        h.update(str(d.relative_to(ROOT)).encode() + b"\0" + (d / "pyproject.toml").read_bytes())
    return h.hexdigest()[:16]


def run(cmd: list[str], **kw) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, capture_output=True, text=True, check=False, **kw)


def source_copy(dest: Path) -> Path:
    """A copy of the files a user would install from: git's tracked and untracked-not-ignored files (else all)."""
    listed = run(["git", "-C", str(ROOT), "ls-files", "-z", "--cached", "--others", "--exclude-standard"])
    if listed.returncode == 0:
        for rel in filter(None, listed.stdout.split("\0")):
            src = ROOT / rel
            if src.is_file() and not SKIP_PARTS & set(Path(rel).parts):
                (dest / rel).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(src, dest / rel)
    else:
        shutil.copytree(ROOT, dest, ignore=shutil.ignore_patterns(*SKIP_PARTS, "*.egg-info"), dirs_exist_ok=True)
    return dest


def tail(p: subprocess.CompletedProcess[str], n: int = 25) -> str:
    return "\n".join((p.stdout + p.stderr).strip().splitlines()[-n:])


def pip_reaches_an_index(python: str, scratch: Path) -> tuple[bool, str]:
    """Whether pip can download a small wheel (``packaging``) from its configured index, and pip's words."""
    p = run([python, "-m", "pip", "download", "--no-deps", "--only-binary=:all:", "-d", str(scratch), "packaging"], timeout=300)
    return p.returncode == 0, tail(p, 8)


def install_args(src: Path) -> list[str]:
    """The ``pip install`` arguments: the core with :data:`ROOT_EXTRAS`, then every plugin and embodiment folder."""
    root, *rest = distributions()
    return [f"{src}{ROOT_EXTRAS}", *(str(src / d.relative_to(root)) for d in rest)]


def build_env(env: Path, src: Path) -> subprocess.CompletedProcess[str]:
    """``python -m venv ENV`` then one ``pip install`` of every distribution of ``src``, dependencies resolved."""
    made = run([sys.executable, "-m", "venv", str(env)])
    if made.returncode != 0:
        return made
    py = str(env / "bin" / "python")
    up = run([py, "-m", "pip", "install", "-q", "--upgrade", "pip>=24", "setuptools>=68"], timeout=600)
    if up.returncode != 0:
        return up
    # --no-compile: byte-compiling every installed package was a third of the build; what runs compiles on import
    return run([py, "-m", "pip", "install", "--disable-pip-version-check", "--no-compile", *install_args(src)], timeout=1200)


@pytest.fixture(scope="module")
def plain_env(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """The cached environment with this tree's distributions in it; timings of each step [s]."""
    cache = Path.home() / ".cache" / "rwsdk" / "plain-pip"
    env = cache / env_key()
    src = source_copy(tmp_path_factory.mktemp("src"))
    timing: dict[str, float] = {}
    py = str(env / "bin" / "python")
    if not (env / MARKER).is_file():
        shutil.rmtree(env, ignore_errors=True)  # a half-built environment
        reach, words = pip_reaches_an_index(sys.executable, tmp_path_factory.mktemp("probe"))
        if not reach:
            pytest.skip(f"pip cannot reach a package index to build the plain-pip environment: {words}")
        t0 = time.perf_counter()
        built = build_env(env, src)
        timing["build"] = time.perf_counter() - t0
        assert built.returncode == 0, f"plain pip install of every distribution failed:\n{tail(built)}"
        (env / MARKER).write_text(json.dumps({"key": env.name, "built_s": timing["build"]}) + "\n")
        for old in cache.iterdir():  # keep one environment: the others were resolved from older pyprojects
            if old != env and old.is_dir():
                shutil.rmtree(old, ignore_errors=True)
    else:
        t0 = time.perf_counter()
        reinstall = ["install", "-q", "--no-deps", "--force-reinstall", "--no-build-isolation", "--no-compile"]
        reinstall += install_args(src)
        again = run([py, "-m", "pip", *reinstall], timeout=1200)
        timing["reinstall"] = time.perf_counter() - t0
        assert again.returncode == 0, f"reinstalling this tree's distributions failed:\n{tail(again)}"
    return {"env": env, "python": py, "rwsdk": str(env / "bin" / "rwsdk"), "timing": timing}


def test_declared_requirements_are_met(plain_env: dict) -> None:
    checked = run([plain_env["python"], "-m", "pip", "check"], timeout=300)
    assert checked.returncode == 0, tail(checked)


def test_the_environment_is_not_the_developer_one(plain_env: dict) -> None:
    """No lock, no --no-deps set: robosuite is not installed there (it comes from ``rwsdk models fetch``)."""
    code = "import importlib.util as u, json; print(json.dumps([u.find_spec(m) is not None for m in ('robosuite', 'rwsdk')]))"
    found = run([plain_env["python"], "-c", code], timeout=120)
    assert found.returncode == 0, tail(found)
    assert json.loads(found.stdout) == [False, True]


def test_every_plugin_loads_with_its_declared_dependencies(plain_env: dict) -> None:
    """``rwsdk plugins`` imports every plugin: one that imports an undeclared package is listed broken."""
    listed = run([plain_env["rwsdk"], "plugins", "--json"], timeout=600)
    assert listed.returncode == 0, tail(listed)
    records = json.loads(listed.stdout)["plugins"]
    assert len(records) >= 40, len(records)
    broken = {f"{r['kind']} {r['name']}": r.get("error") for r in records if r.get("status") != "loaded"}
    assert not broken, broken


def test_rwsdk_demo_runs_after_models_fetch(plain_env: dict, tmp_path: Path) -> None:
    env = {**os.environ, "PATH": f"{plain_env['env'] / 'bin'}{os.pathsep}{os.environ.get('PATH', '')}"}
    env.pop("PYTHONPATH", None)
    t0 = time.perf_counter()
    fetched = run([plain_env["rwsdk"], "models", "fetch"], env=env, timeout=1200)
    t1 = time.perf_counter()
    assert fetched.returncode == 0, f"rwsdk models fetch failed:\n{tail(fetched)}"
    out = tmp_path / "demo"
    demo = run([plain_env["rwsdk"], "demo", "--out", str(out)], env=env, timeout=1200, cwd=tmp_path)
    t2 = time.perf_counter()
    timing = {**plain_env["timing"], "models_fetch": t1 - t0, "demo": t2 - t1}
    print("plain-pip timings [s]: " + ", ".join(f"{k} {v:.1f}" for k, v in timing.items()))
    assert demo.returncode == 0, f"rwsdk demo failed in the plain-pip environment:\n{tail(demo)}"
    report = json.loads((out / "report.json").read_text())
    by_arm = {r["embodiment"]: r for r in report["reports"]}
    assert set(ARMS) <= set(by_arm), sorted(by_arm)
    for arm in ARMS:
        assert "error" not in by_arm[arm], (arm, by_arm[arm].get("error"))
        # arms are retimed where their velocity limits bind: at least the take's frames
        assert 0 < by_arm[arm]["converged_frames"] <= by_arm[arm]["frames"] and by_arm[arm]["frames"] >= report["frames"]
        assert (out / arm / "trajectory.npz").is_file()
    assert report["recording"]["path"].endswith("taco_20231104_010.npz")  # the bundled real take, from the wheel
    assert {r["embodiment"] for r in report["embodiments"] if r["episodes_exported"]} >= set(ARMS)
    assert len(report["exports"]["lerobot"]) >= len(ARMS) and len(report["exports"]["hdf5"]) >= len(ARMS)
