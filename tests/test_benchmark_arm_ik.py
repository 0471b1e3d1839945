"""benchmarks/arm_ik.py over ``all-arms``: arms are timed, an arm + hand composite tagged ``arm`` is left out with
its reason (its arm is benchmarked under its own name), not reported as an AttributeError."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "arm_ik.py"


@pytest.fixture(scope="module")
def arm_ik():
    spec = importlib.util.spec_from_file_location("arm_ik_bench", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_composite_is_skipped_with_its_reason(arm_ik, tmp_path, capsys) -> None:
    import rwsdk

    if "ur5e-inspire-right" not in {r.name for r in rwsdk.list_plugins("embodiment")}:
        pytest.skip("rwsdk-hands (the ur5e-inspire-right composite) is not installed")
    assert "ur5e-inspire-right" in arm_ik.expand(["all-arms"])  # tagged arm: listed, then skipped by kind
    out = tmp_path / "ik.json"
    argv = ["--models", "ur5e-inspire-right", "so100", "--frames", "6", "--repeat", "1", "--backends", "builtin"]
    rc = arm_ik.main([*argv, "--json-out", str(out)])
    assert rc == 0
    rows = json.loads(out.read_text())["rows"]
    skipped = [r for r in rows if r["model"] == "ur5e-inspire-right"]
    assert len(skipped) == 1 and "error" not in skipped[0]
    assert "'arm+hand'" in skipped[0]["skipped"] and "'ur5e'" in skipped[0]["skipped"]
    timed = [r for r in rows if r["model"] == "so100" and r["backend"] == "builtin"]
    assert len(timed) == 2 and all(r["converged"] == 1.0 and r["ms_per_frame"] > 0 for r in timed)
    assert "skipped: kind 'arm+hand'" in capsys.readouterr().out
    assert arm_ik.not_an_arm("so100") is None
    assert "kind 'humanoid'" in arm_ik.not_an_arm("g1")
