"""CI walk-through of docs/add_your_robot.md for a dexterous hand (``--kind hand``) on a robot no first-party plugin
ships: a two-finger hand URDF written for this test (thumb: 2 joints; index: 3 joints, the distal one a URDF
``<mimic>`` of the middle one; a fixed camera mount on the palm that is no finger). Generate -> install ->
`rwsdk check` passes (licence an expected failure) -> fill the licence -> XPASS fails -> drop it -> passes; the
generated tests pass. Plus: the fingertip detection on example-robot-data's Allegro URDF matches the
first-party rwsdk-hands spec, and the hand-specific refusals."""

from __future__ import annotations

import re
import tomllib
from importlib import metadata
from pathlib import Path

import pytest
from test_conformance_template import _erd, finish_walkthrough, install_and_check

from rwsdk.cli.main import main as rwsdk_main
from rwsdk.errors import FileFormatError, ValidationError


def _link(name: str, box: str = "0.02 0.02 0.04", mass: float = 0.02) -> str:
    geo = f'<geometry><box size="{box}"/></geometry>'
    inertia = '<inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/>'
    return f'<link name="{name}"><inertial><mass value="{mass}"/>{inertia}</inertial><visual>{geo}</visual></link>'


def _joint(name: str, parent: str, child: str, xyz: str, kind: str = "revolute", extra: str = "") -> str:
    lim = '<axis xyz="1 0 0"/><limit lower="0" upper="1.5" effort="1" velocity="2"/>' if kind != "fixed" else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="0 0 0"/>{lim}{extra}</joint>')  # fmt: skip


def two_finger_urdf(prismatic: bool = False) -> str:
    """A two-finger gripper-hand: palm, thumb (cmc, ip), index (mcp, pip, dip = 0.8 pip), tips as fixed links."""
    parts = [_link("palm", "0.08 0.03 0.09", 0.3), _link("camera_mount", "0.01 0.01 0.01", 0.01)]
    parts.append(_joint("camera_joint", "palm", "camera_mount", "0 0.02 0", "fixed"))
    chain = [
        ("thumb_cmc", "palm", "thumb_proximal", "0.0 0.035 0.0"),
        ("thumb_ip", "thumb_proximal", "thumb_distal", "0 0 0.04"),
        ("index_mcp", "palm", "index_proximal", "0.0 -0.02 0.05"),
        ("index_pip", "index_proximal", "index_middle", "0 0 0.045"),
        ("index_dip", "index_middle", "index_distal", "0 0 0.03"),
    ]
    for jn, parent, child, xyz in chain:
        parts.append(_link(child))
        mimic = '<mimic joint="index_pip" multiplier="0.8" offset="0.0"/>' if jn == "index_dip" else ""
        parts.append(_joint(jn, parent, child, xyz, "prismatic" if prismatic and jn == "thumb_ip" else "revolute", mimic))
    for tip, parent in (("thumb_tip", "thumb_distal"), ("index_tip", "index_distal")):
        parts += [_link(tip, "0.005 0.005 0.005", 0.001), _joint(f"{tip}_joint", parent, tip, "0 0 0.025", "fixed")]
    return '<?xml version="1.0"?>\n<robot name="twofinger_hand">\n  ' + "\n  ".join(parts) + "\n</robot>\n"


@pytest.fixture
def twofinger(tmp_path: Path) -> Path:
    path = tmp_path / "urdf" / "twofinger_hand.urdf"
    path.parent.mkdir()
    path.write_text(two_finger_urdf())
    return path


def test_walkthrough_add_a_two_finger_hand(tmp_path: Path, twofinger: Path) -> None:
    pytest.importorskip("rwsdk_hands", reason="the hand template's plugins run on rwsdk-hands")
    assert "pincer" not in {ep.name for ep in metadata.entry_points(group="rwsdk.embodiments")}
    args = ["new", "embodiment", "pincer", "--kind", "hand", "--urdf", str(twofinger), "--out", str(tmp_path / "out")]
    assert rwsdk_main([*args, "--maker", "rwsdk tests"]) == 0
    dist = tmp_path / "out" / "rwsdk-pincer"
    robot = dist / "rwsdk_pincer" / "robots" / "pincer"
    text = (robot / "spec.toml").read_text()
    spec = tomllib.loads(text)
    assert spec["kind"] == "hand" and spec["sides"] == ["right"] and spec["fingers"] == ["thumb", "index"]
    assert spec["right"]["palm_frame"] == "palm"
    assert [(p["finger"], p["keypoint"], p["frame"]) for p in spec["right"]["points"]] == [
        ("thumb", 4, "thumb_tip"), ("index", 8, "index_tip"),
    ]  # fmt: skip
    assert spec["right"]["mimic"] == [{"joint": "index_dip", "driver": "index_pip", "multiplier": 0.8, "offset": 0.0}]
    assert "wheel" not in spec["right"]["model"] and spec["right"]["model"]["path"] == "model/twofinger_hand.urdf"
    assert spec["maker"] == "rwsdk tests"  # the model ships in the robot directory: no wheel, paths relative to it
    assert spec["licence"] == "TODO: fill in" and spec["right"]["model"]["upstream"] == "TODO: fill in"

    site = tmp_path / "site"
    _, doc = install_and_check(dist, site, "pincer-right")  # named <id>-<side> like the first-party hands
    assert "4 dof" in next(r["reason"] for r in doc["reports"][0]["results"] if r["check"] == "embodiment.spec_valid")

    # fill the licence (this test's model is our own: CC0-1.0); the stale expected failure fails the run (strict)
    installed = site / "rwsdk_pincer" / "robots" / "pincer"
    lic = "The two-finger test hand model was written for rwsdk's tests and is dedicated to the public domain (CC0-1.0).\n"
    text = text.replace('licence = "TODO: fill in"', 'licence = "CC0-1.0"')
    text = text.replace('upstream = "TODO: fill in"', 'upstream = "rwsdk conformance_tests/test_conformance_template_hand.py"')
    out = finish_walkthrough("pincer-right", site, (robot, installed), text, lic, dist, tmp_path)
    assert "2 passed" in out


def test_hand_fingertips_detected_on_allegro_match_the_first_party_spec(tmp_path: Path) -> None:
    """A copy of example-robot-data's right Allegro URDF, generated as a robot named 'copyhand'."""
    hands = pytest.importorskip("rwsdk_hands")
    from rwsdk.embodiments import load_spec
    from rwsdk.templates import new_embodiment

    share = _erd().parent.parent
    urdf = _erd() / "allegro_hand_description" / "urdf" / "allegro_right_hand.urdf"
    dest = new_embodiment("copyhand", urdf, tmp_path, kind="hand", package_dirs=[share])
    spec = tomllib.loads((dest / "rwsdk_copyhand" / "robots" / "copyhand" / "spec.toml").read_text())
    first = load_spec(hands.robots_dir() / "allegro").sides["right"]
    assert {p["finger"]: p["frame"] for p in spec["right"]["points"]} == {t.finger: t.frame for t in first.tips}
    assert spec["right"]["palm_frame"] == first.palm_frame and spec["fingers"] == ["thumb", "index", "middle", "ring"]
    meshes = set(re.findall(r'filename="([^"]+)"', urdf.read_text()))
    assert len(list((dest / "rwsdk_copyhand" / "robots" / "copyhand" / "model").rglob("*.STL"))) == len(meshes) == 11


def test_hand_template_refusals(tmp_path: Path, twofinger: Path) -> None:
    from rwsdk.templates import new_embodiment

    with pytest.raises(ValidationError, match="fingertips"):
        new_embodiment("pincer", twofinger, tmp_path, kind="hand", fingertips=["thumb_tip", "no_such_link"])
    with pytest.raises(ValidationError, match="side"):
        new_embodiment("pincer", twofinger, tmp_path, kind="hand", side="middle")
    with pytest.raises(ValidationError, match="ee-frame"):
        new_embodiment("pincer", twofinger, tmp_path, kind="hand", ee_frame="index_tip")
    bad = twofinger.with_name("prismatic_hand.urdf")
    bad.write_text(two_finger_urdf(prismatic=True))
    with pytest.raises(FileFormatError, match=r"thumb_ip \(prismatic\)"):
        new_embodiment("pincer", bad, tmp_path, kind="hand")
    dest = new_embodiment("pincer", twofinger, tmp_path, kind="hand", side="left", fingertips=["index_tip", "thumb_tip"])
    spec = tomllib.loads((dest / "rwsdk_pincer" / "robots" / "pincer" / "spec.toml").read_text())
    assert spec["sides"] == ["left"] and [(p["finger"], p["frame"]) for p in spec["left"]["points"]] == [
        ("thumb", "index_tip"), ("index", "thumb_tip"),
    ]  # fmt: skip
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rwsdk-pincer", "urdf"]  # failed runs left nothing behind
