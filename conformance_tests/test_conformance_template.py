"""CI walk-through of docs/add_your_robot.md on a robot no first-party plugin ships: the UR10 URDF of
example-robot-data. Generate -> install -> `rwsdk check` passes (licence an expected failure) -> fill the
licence -> XPASS fails the run -> drop the declaration -> passes; the generated tests pass too."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

from rwsdk.cli.main import main as rwsdk_main
from rwsdk.errors import ValidationError


def _erd() -> Path:
    from rwsdk.kinematics import example_robot_data_dir

    return example_robot_data_dir()


def _install(src: Path, site: Path) -> None:
    p = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "--upgrade", "--quiet", "--target", str(site), str(src)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    if p.returncode and "setuptools" in p.stderr and "satisf" in p.stderr:
        pytest.skip(f"no build backend available to pip here: {p.stderr.strip().splitlines()[-1]}")
    assert p.returncode == 0, p.stderr


def _check(name: str, site: Path, *select: str) -> tuple[int, dict]:
    sel = [a for s in select for a in ("--select", s)]
    p = subprocess.run(
        [sys.executable, "-m", "rwsdk", "check", name, "--path", str(site), "--json", *sel],
        capture_output=True,
        text=True,
        timeout=300,
    )
    return p.returncode, json.loads(p.stdout)


def _statuses(doc: dict) -> dict[str, str]:
    return {r["check"]: r["status"] for r in doc["reports"][0]["results"]}


def install_and_check(dist: Path, site: Path, name: str) -> tuple[dict[str, str], dict]:
    """Steps 1-2 of docs/add_your_robot.md, shared by every template's walk-through: install the generated
    distribution into ``site`` and run ``rwsdk check``; it passes with the licence check as its only
    (declared) expected failure and everything else pass or skip. Returns the statuses and the report."""
    _install(dist, site)
    code, doc = _check(name, site)
    st = _statuses(doc)
    assert code == 0, doc
    assert st["embodiment.licence_provenance"] == "xfail" and st["embodiment.spec_valid"] == "pass"
    assert {s for c, s in st.items() if c != "embodiment.licence_provenance"} <= {"pass", "skip"}
    return st, doc


def finish_walkthrough(name: str, site: Path, dirs: tuple[Path, ...], spec: str, licence: str, dist: Path, cwd: Path) -> str:
    """The last steps of docs/add_your_robot.md, shared by every template's walk-through.

    ``spec`` has its licence filled: the declared expected failure now passes, which fails the run
    (strict); removing the declaration makes it pass; then the generated distribution's own tests run.
    Returns their pytest output.
    """
    for d in dirs:
        (d / "LICENSE").write_text(licence)
        (d / "spec.toml").write_text(spec)
    code, doc = _check(name, site, "embodiment.licence_provenance")
    assert code == 1 and _statuses(doc)["embodiment.licence_provenance"] == "xpass", doc
    spec = re.sub(r"\nexpected_failures = \{[^}]*\}\n", "\n", spec)
    for d in dirs:
        (d / "spec.toml").write_text(spec)
    code, doc = _check(name, site, "embodiment.licence_provenance", "common.declaration")
    assert code == 0 and _statuses(doc)["embodiment.licence_provenance"] == "pass", doc
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}
    p = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(dist / "tests")],
        capture_output=True, text=True, timeout=300, env=env, cwd=str(cwd),
    )  # fmt: skip
    assert p.returncode == 0, p.stdout[-3000:]
    return p.stdout


def test_walkthrough_add_a_ur10(tmp_path: Path) -> None:
    urdf = _erd() / "ur_description" / "urdf" / "ur10_robot.urdf"
    assert "ur10" not in {ep.name for ep in metadata.entry_points(group="rwsdk.embodiments")}
    assert (
        rwsdk_main(["new", "embodiment", "ur10", "--urdf", str(urdf), "--out", str(tmp_path), "--maker", "Universal Robots"]) == 0
    )
    dist = tmp_path / "rwsdk-ur10"
    robot = dist / "rwsdk_ur10" / "robots" / "ur10"
    spec = (robot / "spec.toml").read_text()
    assert (
        'joints = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]'
        in spec
    )
    assert len(list((robot / "model").rglob("*.stl"))) == 7  # the collision meshes travel with the model

    site = tmp_path / "site"
    st, _ = install_and_check(dist, site, "ur10")
    assert st["embodiment.ik_roundtrip"] == "pass" and st["embodiment.pinocchio_model"] == "pass"

    # step 2 of the docs: fill the licence; the stale expected failure now fails the run (strict).
    # The files are edited in the source and in the installed copy (what a reinstall does, minus the build).
    installed = site / "rwsdk_ur10" / "robots" / "ur10"
    lic = [f for f in metadata.distribution("example-robot-data").files or [] if f.name == "LICENSE"]
    text = lic[0].locate().read_text()
    spec = spec.replace('licence = "TODO: fill in"', 'licence = "BSD-2-Clause"')
    spec = spec.replace(
        'upstream = "TODO: fill in"', 'upstream = "https://github.com/Gepetto/example-robot-data (ur_description)"'
    )
    finish_walkthrough("ur10", site, (robot, installed), spec, text, dist, tmp_path)


def test_template_refuses_bad_names_kinds_and_existing_folders(tmp_path: Path) -> None:
    from rwsdk.templates import new_embodiment

    urdf = _erd() / "ur_description" / "urdf" / "ur10_robot.urdf"
    with pytest.raises(ValidationError, match="NAME"):
        new_embodiment("UR-10", urdf, tmp_path)
    with pytest.raises(ValidationError, match="one of arm, hand, humanoid"):
        new_embodiment("ur10", urdf, tmp_path, kind="quadruped")
    with pytest.raises(ValidationError, match="only with --kind hand"):
        new_embodiment("ur10", urdf, tmp_path, fingertips=["wrist_3_link"])
    with pytest.raises(ValidationError, match="ee-frame"):
        new_embodiment("ur10", urdf, tmp_path, ee_frame="no_such_link")
    new_embodiment("ur10", urdf, tmp_path)
    with pytest.raises(ValidationError, match="exists"):
        new_embodiment("ur10", urdf, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rwsdk-ur10"]  # no temporary folder left behind


def test_new_names_the_spec_keys_left_to_fill(tmp_path: Path, capfd) -> None:
    """The closing lines of ``rwsdk new embodiment`` list the spec keys still holding the placeholder (not a
    generic 'TODO fields'), and none once every value was given on the command line."""
    urdf = _erd() / "ur_description" / "urdf" / "ur10_robot.urdf"
    assert rwsdk_main(["new", "embodiment", "ur10", "--urdf", str(urdf), "--out", str(tmp_path / "a")]) == 0
    out = capfd.readouterr().out
    assert "robots/ur10/LICENSE and set maker, licence, model.upstream, model.licence in robots/ur10/spec.toml" in out, out
    full = ["--maker", "UR", "--licence", "BSD-2-Clause", "--model-licence", "BSD-2-Clause", "--upstream", "erd"]
    assert rwsdk_main(["new", "embodiment", "ur10", "--urdf", str(urdf), "--out", str(tmp_path / "b"), *full]) == 0
    out = capfd.readouterr().out
    assert "next: put the model's licence text in robots/ur10/LICENSE, then" in out, out
