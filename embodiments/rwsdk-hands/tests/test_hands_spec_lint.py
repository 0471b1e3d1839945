"""Every hand directory follows the contract: files, keys, entry points, provenance, loadable model."""

from __future__ import annotations

import shutil
from importlib import metadata
from pathlib import Path

import pytest

from rwsdk.embodiments.model_source import resolve
from rwsdk.embodiments.spec import load_spec
from rwsdk.errors import FileFormatError, MissingDependencyError, PluginNotFoundError
from rwsdk_hands import load_embodiment, robots_dir

from hands_testlib import HAND_IDS, HANDS, embodiment


def test_the_shipped_hands_and_sides() -> None:
    expected = {"allegro-right", "allegro-left", "inspire-right", "inspire-left", "ability-right", "ability-left", "shadow-right"}
    expected |= {"dex3-right", "dex3-left"}
    assert expected <= set(HANDS)


def test_every_hand_side_has_an_entry_point() -> None:
    eps = {
        ep.name: ep.value for ep in metadata.entry_points(group="rwsdk.embodiments") if ep.dist and ep.dist.name == "rwsdk-hands"
    }
    composites = {"ur5e-inspire-right": "rwsdk_hands:ur5e_inspire_right"}
    assert eps == {n: "rwsdk_hands:" + n.replace("-", "_") for n in HANDS} | composites


def test_registry_loads_them_by_name() -> None:
    import rwsdk

    for n in HANDS:
        emb = rwsdk.get_plugin("embodiment", n)
        assert emb.name == n and emb.info()["kind"] == "hand" and emb.info()["side"] == n.rsplit("-", 1)[1]


@pytest.mark.parametrize("rid", HAND_IDS)
def test_spec_contract(rid: str) -> None:
    d = robots_dir() / rid
    spec = load_spec(d)
    assert spec.id == rid and "hand" in spec.tags and spec.maker and spec.licence and spec.scaling > 0
    readme = (d / "README.md").read_text()
    for side in spec.sides.values():
        assert side.model.path in readme or Path(side.model.path).name in readme, (
            f"{rid}/README.md does not name {side.model.path}"
        )
        assert side.model.wheel in readme and side.model.licence in (d / "LICENSE").read_text()
        assert {p.finger for p in side.tips} == set(spec.fingers)
        try:
            path, _ = resolve(side.model)
        except MissingDependencyError as exc:
            pytest.skip(f"{rid}: {exc}")
        assert path.is_file() and path.stat().st_size > 1000


@pytest.mark.parametrize("name", HANDS)
def test_info_declares_fingers_mapping_and_provenance(name: str) -> None:
    info = embodiment(name).info()
    side = name.rsplit("-", 1)[1]
    assert info["id"] == name and info["side"] == side and side in info["tags"] and "hand" in info["tags"]
    assert info["fingers"]["thumb"]["keypoint"] == 4
    assert set(info["fingers"]) | set(info["human_fingers_unused"]) == {"thumb", "index", "middle", "ring", "pinky"}
    assert info["model"]["licence"] and info["model"]["upstream"] and info["scaling"] > 0
    assert (
        info["dof"]
        == len(embodiment(name).kinematics.names)
        == {"allegro": 16, "inspire": 12, "ability": 10, "shadow": 18, "dex3": 7}[name.split("-")[0]]
    )


def test_unknown_hand_is_a_plugin_not_found_error() -> None:
    with pytest.raises(PluginNotFoundError, match="allegro-right"):
        load_embodiment("allegro-middle")


def _broken(tmp_path: Path, old: str, new: str) -> Path:
    d = tmp_path / "allegro"
    shutil.copytree(robots_dir() / "allegro", d)
    text = (d / "spec.toml").read_text()
    assert old in text
    (d / "spec.toml").write_text(text.replace(old, new, 1))
    return d


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('kind = "hand"', 'kind = "arm"', "kind must be 'hand'"),
        ("scaling = 1.0", "scaling = -1.0", "scaling must be > 0"),
        ("keypoint = 4\n", "keypoint = 8\n", "must be a thumb keypoint"),
        ('finger = "ring"', 'finger = "pinky"', "must be one of the hand's fingers"),
        ("wrist_rotation = [[1.0, 0.0, 0.0]", "wrist_rotation = [[2.0, 0.0, 0.0]", "proper 3x3 rotation"),
        ("temporal_weight = 0.002", "temporal_weight = -1", "temporal_weight must be a finite number >= 0"),
    ],
    ids=["kind", "scaling", "keypoint", "finger", "rotation", "weight"],
)
def test_broken_specs_name_file_and_key(tmp_path: Path, old: str, new: str, message: str) -> None:
    d = _broken(tmp_path, old, new)
    with pytest.raises(FileFormatError, match=message) as info:
        load_spec(d, "hand")
    assert str(d / "spec.toml") in str(info.value)


def test_missing_readme_is_reported(tmp_path: Path) -> None:
    d = _broken(tmp_path, 'kind = "hand"', 'kind = "hand"')
    (d / "README.md").unlink()
    with pytest.raises(FileFormatError, match=r"README\.md"):
        load_spec(d)


def test_shadow_wrist_is_locked_and_distal_joints_follow() -> None:
    emb = embodiment("shadow-right")
    k = emb.kinematics
    assert "robot0:WRJ0" not in k.joint_names and "robot0:FFJ0" in k.joint_names and "robot0:FFJ0" not in k.names
    assert len(k.names) == 18 and len(emb.side_spec.mimic) == 4
