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


# --- self-calibration, MJCF, names (issue 18) -------------------------------------------------------------------------

SAMPLE = Path(__file__).parents[1] / "embodiments/rwsdk-hands/tests/data/mediapipe_right_hand/right_hand_keypoints.npy"


def five_finger_mjcf(joint: str = 'type="hinge"', extra_asset: str = "", include: str = "", wrist: str = "") -> str:
    """A five-finger MJCF hand written for this test: fingers along +z, bases across y (index at +y), flexion to +x
    (a right hand in the MANO axes), the thumb at the index side; primitive geoms only."""
    fingers = []
    for name, y in (("index", 0.03), ("middle", 0.01), ("ring", -0.01), ("pinky", -0.03)):
        fingers.append(
            f'<body name="{name}_proximal" pos="0 {y} 0.09"><joint name="{name}_mcp" {joint} axis="0 1 0" range="0 1.5"/>'
            f'<geom type="capsule" fromto="0 0 0 0 0 0.045" size="0.008"/>'
            f'<body name="{name}_distal" pos="0 0 0.045"><joint name="{name}_pip" type="hinge" axis="0 1 0" range="0 1.6"/>'
            f'<geom type="capsule" fromto="0 0 0 0 0 0.035" size="0.007"/></body></body>'
        )  # fmt: skip
    thumb = ('<body name="thumb_proximal" pos="0.02 0.045 0.02"><joint name="thumb_cmc" type="hinge" axis="0 0 1" range="0 1.2"/>'
             '<geom type="capsule" fromto="0 0 0 0 0.04 0.02" size="0.009"/><body name="thumb_distal" pos="0 0.04 0.02">'
             '<joint name="thumb_ip" type="hinge" axis="1 0 0" range="-1.2 0"/>'
             '<geom type="capsule" fromto="0 0 0 0 0.03 0" size="0.008"/></body></body>')  # fmt: skip
    return (f'<mujoco model="quad hand">{include}<compiler angle="radian"/><asset>{extra_asset}</asset><worldbody>'
            f'<body name="mount"><body name="palm">{wrist}<geom type="box" pos="0 0 0.045" size="0.012 0.045 0.045"/>'
            f'{thumb}{"".join(fingers)}</body></body></worldbody></mujoco>')  # fmt: skip


def test_mjcf_hand_is_calibrated_from_the_model_alone(tmp_path: Path) -> None:
    """No wheel needed: a five-finger MJCF generates a spec whose palm, wrist and scale are the proposal, and the generic
    hand loads it (Pinocchio's MJCF parser) and retargets real frames."""
    import numpy as np

    from rwsdk.embodiments.package import load_directory
    from rwsdk.templates import new_embodiment
    from rwsdk.templates.hand_calibrate import HUMAN_PALM

    xml = tmp_path / "model" / "quad_hand.xml"
    xml.parent.mkdir()
    xml.write_text(five_finger_mjcf())
    dest = new_embodiment("quad-hand", xml, tmp_path / "out", kind="hand", meta={"maker": "rwsdk tests"})
    robot = dest / "rwsdk_quad_hand" / "robots" / "quad-hand"
    spec = tomllib.loads((robot / "spec.toml").read_text())
    side = spec["right"]
    assert spec["id"] == "quad-hand" and side["model"] == {**side["model"], "format": "mjcf", "path": "model/quad_hand.xml"}
    assert side["palm_frame"] == "palm" and spec["fingers"] == ["thumb", "index", "middle", "ring", "pinky"]
    assert np.allclose(side["wrist_rotation"], np.eye(3))  # the MANO axes of this hand are the palm's own
    s = spec["scaling"]  # mounting face (palm bottom, z = 0) -> middle tip (capsule end) 0.177 m over the human 0.19 m
    assert s == pytest.approx(0.177 / 0.19, abs=0.006)
    assert np.allclose(side["wrist_xyz"], [0.0, 0.0, 0.09 - s * HUMAN_PALM], atol=1e-6)
    tips = {p["finger"]: (p["frame"], p.get("xyz")) for p in side["points"]}
    assert tips["middle"][0] == "middle_distal" and tips["middle"][1][2] == pytest.approx(0.035 + 0.007, abs=1e-4)
    readme = (robot / "README.md").read_text()
    assert "flex along it with mean cosine 1.00" in readme and "line across" not in readme  # evidence, in words
    assert "principal axis of the 4 non-thumb bases" in readme
    import rwsdk

    emb = load_directory(robot, "right")
    demo = rwsdk.load_demo(SAMPLE, reader="mediapipe")
    traj = emb.retarget(demo, hand="right")
    err = traj.metadata["hand_metrics"]["fingertip_err_mean_m"]
    assert traj.q.shape == (621, 10) and err < 0.05  # a toy hand without abduction: measured 42 mm
    import dataclasses

    from rwsdk.embodiments.hand import HandEmbodiment

    sd = emb.side_spec  # the palm turned half a turn about z (thumb and palm normal swapped sides) is much worse
    turned = dataclasses.replace(sd, wrist=sd.wrist @ np.diag([-1.0, -1.0, 1.0, 1.0]))
    other = HandEmbodiment(dataclasses.replace(emb.spec, sides={"right": turned}), "right").retarget(demo, hand="right")
    assert other.metadata["hand_metrics"]["fingertip_err_mean_m"] > 1.5 * err
    with pytest.raises(ValidationError, match="left hand"):
        new_embodiment("quad-hand", xml, tmp_path / "out2", kind="hand", side="left")  # its fingers flex to the right side


def test_joints_above_the_palm_are_locked(tmp_path: Path) -> None:
    """A wrist joint moving the palm (as in the Shadow model) is locked at 0 in the spec; the hand loads without it."""
    from rwsdk.embodiments.package import load_directory
    from rwsdk.templates import new_embodiment

    xml = tmp_path / "wristed_hand.xml"
    xml.write_text(five_finger_mjcf(wrist='<joint name="wrist_flex" type="hinge" axis="1 0 0" range="-1 1"/>'))
    dest = new_embodiment("wristed", xml, tmp_path / "out", kind="hand")
    robot = dest / "rwsdk_wristed" / "robots" / "wristed"
    side = tomllib.loads((robot / "spec.toml").read_text())["right"]
    assert side["locked"] == {"wrist_flex": 0.0} and side["palm_frame"] == "palm"
    emb = load_directory(robot, "right")
    assert "wrist_flex" not in emb.kinematics.names and len(emb.kinematics.names) == 10


def test_mjcf_names_reach_the_spec_only_through_the_serializer(tmp_path: Path) -> None:
    """A body name holding a newline and a TOML table header stays one string value (frames, comments, README)."""
    from rwsdk.templates import new_embodiment

    xml = tmp_path / "evil_hand.xml"
    xml.write_text(five_finger_mjcf().replace('"index_distal"', '"index_distal&#10;[evil]&#10;x = &quot;1&quot;"'))
    dest = new_embodiment("evil", xml, tmp_path / "out", kind="hand")
    spec = tomllib.loads((dest / "rwsdk_evil" / "robots" / "evil" / "spec.toml").read_text())
    assert "evil" not in spec and "x" not in spec
    frames = [p["frame"] for p in spec["right"]["points"]]
    assert 'index_distal\n[evil]\nx = "1"' in frames


def test_mjcf_hand_refusals(tmp_path: Path) -> None:
    from rwsdk.templates import new_embodiment

    folder = tmp_path / "m"
    folder.mkdir()
    (tmp_path / "outside.stl").write_text("solid x\nendsolid x\n")
    (folder / "link.stl").symlink_to(tmp_path / "outside.stl")
    cases = {
        "include": (five_finger_mjcf(include='<include file="other.xml"/>'), "include"),
        "dotdot": (five_finger_mjcf(extra_asset='<mesh name="m" file="../outside.stl"/>'), r"leaves the MJCF's folder \(\.\.\)"),
        "absolute": (five_finger_mjcf(extra_asset=f'<mesh name="m" file="{tmp_path / "outside.stl"}"/>'), "relative"),
        "symlink": (five_finger_mjcf(extra_asset='<mesh name="m" file="link.stl"/>'), "symlink"),
        "slide": (five_finger_mjcf(joint='type="slide"'), "hinge"),
    }
    for name, (text, match) in cases.items():
        xml = folder / f"{name}.xml"
        xml.write_text(text)
        with pytest.raises(FileFormatError, match=match):
            new_embodiment("quad", xml, tmp_path / "out", kind="hand")
    with pytest.raises(FileFormatError, match=r"\.urdf or \.xacro"):
        new_embodiment("quad", folder / "slide.xml", tmp_path / "out", kind="arm")  # MJCF: hands only
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_names_follow_the_first_party_convention(tmp_path: Path, twofinger: Path) -> None:
    from rwsdk.templates import entry_name, new_embodiment

    dest = new_embodiment("pincer-left", twofinger, tmp_path, kind="hand")  # the side from the name, like allegro-left
    project = tomllib.loads((dest / "pyproject.toml").read_text())["project"]
    assert dest.name == "rwsdk-pincer" and project["entry-points"]["rwsdk.embodiments"] == {
        "pincer-left": "rwsdk_pincer:pincer_left"
    }
    assert tomllib.loads((dest / "rwsdk_pincer/robots/pincer/spec.toml").read_text())["sides"] == ["left"]
    dest = new_embodiment("two-finger", twofinger, tmp_path, kind="hand")
    project = tomllib.loads((dest / "pyproject.toml").read_text())["project"]
    assert project["entry-points"]["rwsdk.embodiments"] == {"two-finger-right": "rwsdk_two_finger:two_finger_right"}
    assert (dest / "rwsdk_two_finger/robots/two-finger/spec.toml").is_file() and (
        dest / "tests/test_two_finger_conformance.py"
    ).is_file()
    dest = new_embodiment("two-arm", twofinger, tmp_path, kind="arm")  # an arm is called by its id: - becomes _
    assert tomllib.loads((dest / "pyproject.toml").read_text())["project"]["entry-points"]["rwsdk.embodiments"] == {
        "two_arm": "rwsdk_two_arm:two_arm"
    }  # fmt: skip
    assert entry_name("two-finger", "hand") == "two-finger-right" and entry_name("xy-left", "hand") == "xy-left"
    with pytest.raises(ValidationError, match="side"):
        new_embodiment("pincer-left", twofinger, tmp_path / "o", kind="hand", side="right")
    for bad in ("-pincer", "pin--cer", "pincer_", "Pincer", "p", "pin cer"):
        with pytest.raises(ValidationError, match="NAME"):
            new_embodiment(bad, twofinger, tmp_path / "o", kind="hand")


def _robosuite_hand(file: str) -> Path:
    from rwsdk.embodiments.model_source import ModelSource, resolve
    from rwsdk.errors import MissingDependencyError

    try:
        return Path(resolve(ModelSource("robosuite", f"robosuite/models/assets/grippers/{file}", "mjcf", (), "", ""))[0])
    except MissingDependencyError as exc:
        pytest.skip(f"robosuite's hand MJCF is not installed: {exc}")


def test_walkthrough_fourier_hand_mjcf_no_first_party_plugin_ships(tmp_path: Path) -> None:
    """CI walk: robosuite's Fourier hand MJCF (no first-party plugin ships it) -> generate -> install -> `rwsdk check`
    passes (ik_roundtrip included) with no edit but the licence; its fingertip error on the 621 real frames measured
    against Allegro's (measured: 15.6 mm vs 7.9 mm, 1.98x: two flexion joints per finger and no abduction, like the
    first-party Inspire at 20.1 mm and Ability at 16.7 mm)."""
    import numpy as np

    import rwsdk
    from rwsdk.embodiments.package import load_directory

    hands = pytest.importorskip("rwsdk_hands", reason="the hand template's plugins run on rwsdk-hands")
    xml = _robosuite_hand("fourier_right_hand.xml")
    assert not {ep.name for ep in metadata.entry_points(group="rwsdk.embodiments")} & {"fourier-hand-right", "fourier-right"}
    args = ["new", "embodiment", "fourier-hand", "--kind", "hand", "--urdf", str(xml), "--out", str(tmp_path / "out")]
    assert rwsdk_main([*args, "--maker", "Fourier Intelligence"]) == 0
    dist = tmp_path / "out" / "rwsdk-fourier-hand"
    spec = tomllib.loads((dist / "rwsdk_fourier_hand/robots/fourier-hand/spec.toml").read_text())
    assert spec["right"]["palm_frame"] == "r_palm" and spec["right"]["model"]["format"] == "mjcf"
    # r_palm: fingers along -z, flexion towards +y, thumb side +x (the model's geometry, read by eye from its bodies)
    assert np.allclose(spec["right"]["wrist_rotation"], [[0, 1, 0], [1, 0, 0], [0, 0, -1]])
    st, _ = install_and_check(dist, tmp_path / "site", "fourier-hand-right")
    assert st["embodiment.ik_roundtrip"] == "pass" and st["embodiment.jacobian_fd"] == "pass"
    demo = rwsdk.load_demo(SAMPLE, reader="mediapipe")
    four = load_directory(tmp_path / "site/rwsdk_fourier_hand/robots/fourier-hand", "right").retarget(demo, hand="right")
    allegro = hands.load_embodiment("allegro-right").retarget(demo, hand="right")
    e4, ea = (t.metadata["hand_metrics"]["fingertip_err_mean_m"] for t in (four, allegro))
    assert e4 < 0.018 and e4 / ea < 2.2, (e4, ea)
