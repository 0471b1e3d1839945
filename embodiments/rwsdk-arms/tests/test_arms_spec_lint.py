"""Every robot directory follows the contract: files, keys, entry point, provenance, loadable model."""

from __future__ import annotations

import shutil
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

from rwsdk.embodiments.model_source import resolve, wheel_version
from rwsdk.embodiments.spec import load_spec
from rwsdk.errors import FileFormatError
from rwsdk_arms import robots_dir

from arms_helpers import ROBOTS

EXPECTED = {"ur5e", "panda", "iiwa7", "kinova_gen3", "sawyer", "xarm7", "so100"}


def test_the_seven_arms_are_shipped() -> None:
    assert set(ROBOTS) == EXPECTED


def test_every_robot_has_an_entry_point() -> None:
    eps = {
        ep.name: ep.value for ep in metadata.entry_points(group="rwsdk.embodiments") if ep.dist and ep.dist.name == "rwsdk-arms"
    }
    assert eps == {rid: f"rwsdk_arms:{rid}" for rid in ROBOTS}


@pytest.mark.parametrize("rid", ROBOTS)
def test_spec_contract(rid: str) -> None:
    d = robots_dir() / rid
    spec = load_spec(d)
    assert spec.id == rid and spec.kind == "arm"
    assert {"arm", "parallel-gripper"} <= set(spec.tags)
    assert spec.maker and spec.licence and spec.model.licence and spec.model.upstream
    assert len(spec.joints) == spec.dof == len(spec.home)
    assert spec.gripper.stroke > 0 and len(spec.gripper.joints) == len(spec.gripper.open)
    assert np.allclose(spec.tcp[3], [0, 0, 0, 1]) and abs(np.linalg.det(spec.tcp[:3, :3]) - 1) < 1e-9
    # base behind the object along -y, facing it; the object above the table
    assert spec.base.pose[1, 3] < -0.1 and spec.base.table_z < 0 and spec.base.reach_box > 0
    readme = (d / "README.md").read_text()
    for needed in (spec.model.wheel, spec.model.path, spec.maker.split()[0], spec.gripper.name.split()[0]):
        assert needed in readme, f"{rid}/README.md does not mention {needed!r}"
    assert ("not part of the kinematic model" in " ".join(readme.lower().split())) != spec.gripper.in_model
    assert spec.model.licence in (d / "LICENSE").read_text()


@pytest.mark.parametrize("rid", ROBOTS)
def test_model_file_is_shipped_by_its_wheel(rid: str) -> None:
    spec = load_spec(robots_dir() / rid)
    path, _ = resolve(spec.model)
    assert path.is_file() and path.stat().st_size > 1000
    assert wheel_version(spec.model.wheel)
    assert path.suffix == {"urdf": ".urdf", "mjcf": ".xml"}[spec.model.format]


def _broken_copy(tmp_path: Path, rid: str, old: str, new: str) -> Path:
    d = tmp_path / rid
    shutil.copytree(robots_dir() / rid, d)
    text = (d / "spec.toml").read_text()
    assert old in text
    (d / "spec.toml").write_text(text.replace(old, new, 1))
    return d


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("dof = 7", "dof = 6", "[kinematics].joints must list 6"),
        ('format = "urdf"', 'format = "sdf"', "[model].format must be one of"),
        ("stroke = 0.08 ", "stroke = -0.08 ", "[gripper].stroke"),
        ('id = "panda"', 'id = "franka"', "must equal the directory name"),
        ("table_z = -0.05", 'table_z = "low"', "[base].table_z must be a number"),
        ("xyz = [0.0, -0.45, -0.05]", "xyz = [0.0, -0.45]", "[base].xyz must be an array of 3"),
        ("pos_weight = 1.0", "pos_weight = -1.0", "[retarget].pos_weight"),
        ("in_model = true", "", "[gripper].in_model must be true or false"),
        ('ee_frame = "panda_hand_tcp"', 'ee_frame = "panda_hand_tcp', "invalid TOML"),
        ("symmetric = true", 'symmetric = "yes"', "[gripper].symmetric must be true or false"),
    ],
    ids=["dof", "format", "stroke", "id", "table_z", "xyz", "weight", "in_model", "syntax", "symmetric"],
)
def test_broken_spec_names_the_key(tmp_path: Path, old: str, new: str, message: str) -> None:
    d = _broken_copy(tmp_path, "panda", old, new)
    with pytest.raises(FileFormatError) as err:
        load_spec(d)
    assert message in str(err.value) and str(d / "spec.toml") in str(err.value)


def test_missing_readme_is_reported(tmp_path: Path) -> None:
    d = tmp_path / "ur5e"
    shutil.copytree(robots_dir() / "ur5e", d)
    (d / "README.md").unlink()
    with pytest.raises(FileFormatError, match=r"README\.md"):
        load_spec(d)


def test_bad_tcp_matrix_is_rejected(tmp_path: Path) -> None:
    d = _broken_copy(tmp_path, "so100", "[0.0, 1.0, 0.0, -0.033],", "[0.0, 2.0, 0.0, -0.033],")
    with pytest.raises(FileFormatError, match="not a rigid transform"):
        load_spec(d)


def test_missing_wheel_names_the_install_command(tmp_path: Path) -> None:
    from rwsdk.errors import MissingDependencyError

    d = _broken_copy(tmp_path, "ur5e", 'wheel = "robosuite"', 'wheel = "robosuite-not-installed"')
    with pytest.raises(MissingDependencyError, match="robosuite-not-installed"):
        resolve(load_spec(d).model)


def test_file_missing_from_the_wheel_is_reported(tmp_path: Path) -> None:
    d = _broken_copy(tmp_path, "panda", "urdf/panda.urdf", "urdf/panda_v2.urdf")
    with pytest.raises(FileFormatError, match="not shipped by the installed example-robot-data"):
        resolve(load_spec(d).model)


def test_rename_links_changes_only_that_link(tmp_path: Path) -> None:
    import xml.etree.ElementTree as ET

    from rwsdk.embodiments.urdf_patch import rename_links

    spec = load_spec(robots_dir() / "so100")
    original = Path(str(metadata.distribution(spec.model.wheel).locate_file(spec.model.path)))
    patched, _ = resolve(spec.model)
    a, b = ET.parse(original).getroot(), ET.parse(patched).getroot()
    links_a = [e.get("name") for e in a.iter("link")]
    links_b = [e.get("name") for e in b.iter("link")]
    assert links_b == ["gripper_link" if n == "gripper" else n for n in links_a]
    assert [e.get("name") for e in a.iter("joint")] == [e.get("name") for e in b.iter("joint")]
    assert [e.get("link") for e in b.iter("parent")].count("gripper_link") == 1  # the jaw joint's parent
    assert "gripper" not in [e.get("link") for e in b.iter("child")]
    with pytest.raises(FileFormatError, match="no link named 'palm'"):
        rename_links(original, {"palm": "hand"})
    with pytest.raises(FileFormatError, match="already a link"):
        rename_links(original, {"gripper": "jaw"})
