"""Every humanoid robot directory follows the contract: files, keys, entry point, provenance, loadable model."""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

import pytest

from rwsdk.embodiments.spec import load_spec
from rwsdk.errors import FileFormatError
from rwsdk_humanoids import robot_ids, robots_dir

from humanoid_helpers import HUMANOIDS, edited_robot_dir, embodiment


def test_the_three_humanoids_are_shipped() -> None:
    assert set(robot_ids()) == {*HUMANOIDS, "g1_hands"}  # g1_hands (G1 + Dex3-1 hands): test_humanoid_g1_hands.py


def test_every_robot_has_an_entry_point() -> None:
    eps = {
        e.name: e.value for e in metadata.entry_points(group="rwsdk.embodiments") if e.dist and e.dist.name == "rwsdk-humanoids"
    }
    assert eps == {rid: f"rwsdk_humanoids:{rid}" for rid in robot_ids()}


@pytest.mark.parametrize("rid", HUMANOIDS)
def test_spec_contract_and_model(rid: str) -> None:
    d = robots_dir() / rid
    spec = load_spec(d)
    assert "humanoid" in spec.tags and spec.maker and spec.model.licence and spec.model.upstream
    readme = (d / "README.md").read_text()
    for needed in (spec.model.wheel, spec.model.path, spec.maker.split()[0]):
        assert needed in readme, f"{rid}/README.md does not mention {needed!r}"
    assert spec.model.licence in (d / "LICENSE").read_text()
    emb = embodiment(rid)
    info = emb.info()
    assert info["kind"] == "humanoid" and info["dof"] == spec.dof == emb.model.dof
    lo, hi = emb.joint_limits()
    assert lo.shape == hi.shape == (spec.dof,) and (lo < hi).all()
    assert emb.name == rid and {p.human for p in spec.body_map} >= {"pelvis", "left_ankle", "right_wrist"}


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [('kind = "humanoid"', 'kind = "arm"', "kind must be 'humanoid'"),
     ('parent = "left_knee", weight = 3.0', 'parent = "left_shin", weight = 3.0', "is not a key of [body_map]"),
     ("max_iters = 6", "max_iter = 6", "[retarget].max_iter: unknown key"),
     ("[0.12, 0.03, -0.035]", "[0.12, 0.03]", "[feet.left].corners"),
     ('pelvis = { link = "pelvis", weight = 5.0 }', 'pelvis = { link = "pelvis", weight = -5.0 }', "weight must be >= 0")],
    ids=["kind", "parent", "retarget-key", "corners", "weight"],
)  # fmt: skip
def test_broken_spec_names_the_key(tmp_path: Path, old: str, new: str, message: str) -> None:
    d = edited_robot_dir(tmp_path, "g1", old, new)
    with pytest.raises(FileFormatError) as err:
        load_spec(d, "humanoid")
    assert message in str(err.value) and str(d / "spec.toml") in str(err.value)


def test_missing_frame_is_reported(tmp_path: Path) -> None:
    from rwsdk.embodiments.humanoid import HumanoidEmbodiment

    d = edited_robot_dir(tmp_path, "g1", 'link = "left_knee_link"', 'link = "left_knee_lnk"')
    with pytest.raises(FileFormatError, match="left_knee_lnk"):
        HumanoidEmbodiment.from_directory(d).model  # noqa: B018
