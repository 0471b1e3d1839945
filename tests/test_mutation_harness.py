"""The mutation harness (tools/mutation.py) on a bounded subset: each plausible bug applied to a copy of the
committed tree makes its tests fail (docs/testing.md). The full set runs with ``python tools/mutation.py``."""

from __future__ import annotations

import importlib.util
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
TOOL = REPO / "tools" / "mutation.py"


def _harness():
    spec = importlib.util.spec_from_file_location("rwsdk_mutation_harness", TOOL)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses resolve the module by name
    spec.loader.exec_module(mod)
    return mod


def _git_checkout() -> bool:
    if shutil.which("git") is None:
        return False
    p = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--verify", "HEAD"], capture_output=True, text=True)
    return p.returncode == 0


def test_every_mutation_applies_to_the_committed_tree() -> None:
    """Each snippet is exactly once in its file (else the harness reports it as not applied)."""
    h = _harness()
    assert len({m.name for m in h.MUTATIONS}) == len(h.MUTATIONS) >= 6
    for m in h.MUTATIONS:
        text = (REPO / m.path).read_text()
        assert text.count(m.old) == 1, f"{m.name}: snippet found {text.count(m.old)} times in {m.path}"
        assert m.old != m.new and m.tests
        assert h.module_of(m.path).split(".")[0] in ("rwsdk", *{p.name.replace("-", "_") for p in REPO.glob("*/rwsdk-*")})


def test_ci_subset_of_mutations_is_killed() -> None:
    if not _git_checkout():
        pytest.skip("not a git checkout: the harness copies a commit with git worktree")
    h = _harness()
    p = subprocess.run(
        [sys.executable, str(TOOL), "--only", ",".join(h.CI_SUBSET), "--json"],
        capture_output=True, text=True, timeout=600, cwd=REPO,
    )  # fmt: skip
    results = json.loads(p.stdout)
    assert [r["mutation"] for r in results] == list(h.CI_SUBSET)
    assert all(r["status"] == "killed" for r in results), results
    assert p.returncode == 0, p.stderr[-2000:]
