"""The optional ``[sim]`` and ``[grasp]`` tables of an arm spec: parsing, typed errors and the grasp defaults
reaching the estimator (SO-100: a straight approach)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

import rwsdk
from rwsdk.embodiments.arm.settings import GraspDefaults, SimSettings
from rwsdk.embodiments.spec import load_spec
from rwsdk.errors import FileFormatError
from rwsdk_arms import robots_dir

from arms_helpers import embodiment


def test_so100_declares_its_sim_and_grasp_settings_with_their_reasons() -> None:
    spec = load_spec(robots_dir() / "so100")
    assert spec.sim.armature == pytest.approx(0.3) and spec.sim.cone == "elliptic" and spec.sim.impratio == 10.0
    assert "of 20" in spec.sim.reason and "speed 2" in spec.grasp.reason
    assert spec.grasp.estimator == "robowheel_grasp" and spec.grasp.options == {"approach_straight": True}
    assert spec.gripper.sim_grasp == "physics"  # no weld declared any more
    info = embodiment("so100").info()
    assert info["sim"]["cone"] == "elliptic" and info["grasp"]["options"] == {"approach_straight": True}


def test_an_arm_without_the_tables_keeps_the_shared_defaults() -> None:
    spec = load_spec(robots_dir() / "panda")
    assert spec.sim == SimSettings() and spec.sim.empty
    assert spec.grasp.options == {} and spec.grasp.reason == ""


def _with_tables(tmp_path: Path, toml: str) -> Path:
    d = tmp_path / "panda"
    shutil.copytree(robots_dir() / "panda", d)
    (d / "spec.toml").write_text((d / "spec.toml").read_text() + "\n" + toml + "\n")
    return d


@pytest.mark.parametrize(
    ("toml", "message"),
    [
        ('[sim]\narmature = -1.0\nreason = "r"', r"\[sim\]\.armature must be in"),
        ('[sim]\ncone = "round"\nreason = "r"', r"\[sim\]\.cone must be one of"),
        ('[sim]\nimpratio = 10.0\nreason = "r"', "elliptic cones only"),
        ('[sim]\ncone = "elliptic"\nimpratio = 0.5\nreason = "r"', r"\[sim\]\.impratio must be in"),
        ("[sim]\narmature = 0.2", r"\[sim\]\.reason is missing"),
        ('[sim]\narmature = 0.2\nreason = " "', "must say what was measured"),
        ('[sim]\nreason = "r"', "sets nothing"),
        ('[sim]\narmature = 0.2\ntimestep = 0.001\nreason = "r"', r"unknown key\(s\) \['timestep'\]"),
        ('[sim]\narmature = "heavy"\nreason = "r"', r"\[sim\]\.armature must be a number"),
        ('[grasp]\nreason = "r"', r"table \[grasp\.options\] is missing"),
        ('[grasp]\noptions = {}\nreason = "r"', r"\[grasp\]\.options is empty"),
        ('[grasp]\noptions = { approach_straight = [1, 2] }\nreason = "r"', r"\[grasp\]\.options\.approach_straight"),
        ("[grasp]\noptions = { approach_straight = true }", r"\[grasp\]\.reason is missing"),
        ('[grasp]\nestimator = 3\noptions = { a = true }\nreason = "r"', r"\[grasp\]\.estimator must be a string"),
    ],
    ids=[
        "armature-negative", "cone-unknown", "impratio-pyramidal", "impratio-small", "sim-no-reason", "sim-blank-reason",
        "sim-empty", "sim-unknown-key", "armature-string", "grasp-no-options", "grasp-empty-options", "grasp-option-array",
        "grasp-no-reason", "grasp-estimator-number",
    ],
)  # fmt: skip
def test_bad_settings_are_named(tmp_path: Path, toml: str, message: str) -> None:
    with pytest.raises(FileFormatError, match=message):
        load_spec(_with_tables(tmp_path, toml))


def test_valid_settings_parse(tmp_path: Path) -> None:
    d = _with_tables(
        tmp_path, '[sim]\narmature = 0.2\nreason = "measured"\n\n[grasp]\noptions = { align_closing = true }\nreason = "m"'
    )
    spec = load_spec(d)
    assert spec.sim == SimSettings(0.2, None, None, "measured")
    assert spec.grasp == GraspDefaults("robowheel_grasp", {"align_closing": True}, "m")


def test_grasp_defaults_go_to_their_estimator_only_and_a_caller_wins() -> None:
    g = GraspDefaults("robowheel_grasp", {"approach_straight": True, "align_closing": False}, "r")
    assert g.for_estimator("robowheel_grasp", {}) == {"approach_straight": True, "align_closing": False}
    assert g.for_estimator("robowheel_grasp", {"approach_straight": False}) == {
        "approach_straight": False,
        "align_closing": False,
    }
    assert g.for_estimator("another_estimator", {"x": 1}) == {"x": 1}


def test_so100_retargets_through_a_straight_approach_unless_told_otherwise() -> None:
    demo = rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=0))[0]
    arm = embodiment("so100")
    straight = rwsdk.retarget(demo, arm).metadata["grasp"]
    assert "approach" in straight, straight
    plain = rwsdk.retarget(demo, arm, estimator_options={"approach_straight": False}).metadata.get("grasp", {})
    assert "approach" not in plain


def test_the_templates_commented_tables_parse_once_uncommented(tmp_path: Path) -> None:
    from importlib.resources import files

    text = (files("rwsdk") / "templates" / "embodiment_arm" / "spec.toml.tmpl").read_text()
    block = text[text.index("# [sim]") :].split("\n\n")[0]
    toml = "\n".join(line[2:].split("  #")[0].rstrip() for line in block.splitlines() if line.startswith("# "))
    spec = load_spec(_with_tables(tmp_path, toml))
    assert spec.sim.cone == "elliptic" and spec.grasp.options == {"approach_straight": True}
