"""numba's kernel cache is keyed by the kernels' source (rwsdk._numba_cache): a kernel that inlines a changed
function from another file never runs from a stale cache."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from rwsdk import _numba_cache

PROBE = "import rwsdk, numba; print(numba.config.CACHE_DIR)"


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME")}
    return env | extra


def test_the_kernel_modules_are_found() -> None:
    names = {str(p.relative_to(_numba_cache.PACKAGE)) for p in _numba_cache.kernel_sources()}
    # the solver core and two of its callers in other files: the case that went stale
    assert {"ik/lm_core.py", "ik/box_qp.py", "embodiments/humanoid/kernels.py", "embodiments/hand/lm.py"} <= names


def test_import_rwsdk_points_numba_at_the_keyed_folder(tmp_path: Path) -> None:
    pytest.importorskip("numba")
    got = subprocess.run([sys.executable, "-c", PROBE], env=_env(XDG_CACHE_HOME=str(tmp_path)), capture_output=True,
                         text=True, check=True).stdout.strip()  # fmt: skip
    assert got == str(tmp_path / "rwsdk" / "numba" / _numba_cache.cache_key())
    first = subprocess.run([sys.executable, "-c", "import numba, rwsdk; print(numba.config.CACHE_DIR)"],
                           env=_env(XDG_CACHE_HOME=str(tmp_path)), capture_output=True, text=True, check=True)  # fmt: skip
    assert first.stdout.strip() == got  # numba imported before rwsdk: its config attribute is set instead


def test_a_users_numba_cache_dir_stands(tmp_path: Path) -> None:
    pytest.importorskip("numba")
    mine = str(tmp_path / "mine")
    got = subprocess.run([sys.executable, "-c", PROBE], env=_env(NUMBA_CACHE_DIR=mine), capture_output=True, text=True,
                         check=True).stdout.strip()  # fmt: skip
    assert got == mine


def test_the_key_changes_with_a_callee_in_another_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pkg = tmp_path / "rwsdk"
    for rel in ("ik/lm_core.py", "embodiments/humanoid/kernels.py", "core/runs.py"):
        (pkg / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(_numba_cache.PACKAGE / rel, pkg / rel)
    monkeypatch.setattr(_numba_cache, "PACKAGE", pkg)
    key = _numba_cache.cache_key()
    assert [p.name for p in _numba_cache.kernel_sources()] == ["kernels.py", "lm_core.py"]  # runs.py has no kernel
    (pkg / "core" / "runs.py").write_text("# an edit outside the kernels\n")
    assert _numba_cache.cache_key() == key
    lm = pkg / "ik" / "lm_core.py"
    lm.write_text(lm.read_text() + "\n# the step changed\n")  # the humanoid kernels' file is untouched
    assert _numba_cache.cache_key() != key
