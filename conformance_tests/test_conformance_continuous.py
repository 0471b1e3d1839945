"""An arm with URDF ``continuous`` joints through the template and the whole suite: the Kinova Jaco2 (j2s6s200) of
example-robot-data, joints 1, 4 and 6 continuous. Generate -> install -> every check passes (licence an expected
failure, MuJoCo not detected), the continuous joints reported without limits (-inf / +inf)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from test_conformance_template import _erd, install_and_check

pytest.importorskip("pinocchio", reason="the robotics extra (pin) is not installed")


def test_generated_jaco_with_continuous_joints_conforms(tmp_path: Path) -> None:
    urdf = _erd() / "kinova_description" / "robots" / "kinova.urdf"
    out, site = tmp_path / "src", tmp_path / "site"
    p = subprocess.run(
        [sys.executable, "-m", "rwsdk", "new", "embodiment", "jaco", "--urdf", str(urdf), "--ee-frame", "j2s6s200_end_effector",
         "--package-dir", str(_erd().parent.parent), "--maker", "Kinova", "--out", str(out)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    st, doc = install_and_check(out / "rwsdk-jaco", site, "jaco")
    assert st.pop("embodiment.licence_provenance") == "xfail" and st.pop("embodiment.mujoco_agreement") == "skip"
    assert set(st.values()) == {"pass"}, st
    results = {r["check"]: r for r in doc["reports"][0]["results"]}
    assert "(3 continuous)" in results["embodiment.neutral_within_limits"]["reason"]
    assert results["embodiment.ik_roundtrip"]["details"]["rate"] == 1.0
