"""CI walk-through of docs/add_your_robot.md for a humanoid (``--kind humanoid``) on a robot no first-party plugin
ships: Aldebaran's Romeo (``romeo_small.urdf`` of example-robot-data, 31 joints). Generate -> the body map, feet and
sole corners detected from the joint tree -> install -> `rwsdk check` passes (licence an expected failure) -> the
installed plugin retargets 2.5 s of the real CMU BVH walk -> fill the licence -> XPASS fails -> drop it -> passes;
the generated tests pass. Plus: the scan on the first-party G1 URDF finds the G1 spec's links, a link the scan
cannot find is a placeholder that stops the plugin from loading, and the humanoid-specific refusals."""

from __future__ import annotations

import tomllib
import xml.etree.ElementTree as ET
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest
from conformance_helpers import DATA
from scipy.spatial.transform import Rotation
from test_conformance_template import _check, _erd, _install, finish_walkthrough, install_and_check

import rwsdk
from rwsdk.cli.main import main as rwsdk_main
from rwsdk.errors import FileFormatError, ValidationError
from rwsdk.plugins.registry import Registry

ROMEO_BODY = {
    "pelvis": "body", "left_hip": "LHipPitchLink", "left_knee": "LKneePitchLink", "left_ankle": "l_ankle",
    "left_toe": "l_ankle", "right_hip": "RHipPitchLink", "right_knee": "RKneePitchLink", "right_ankle": "r_ankle",
    "right_toe": "r_ankle", "left_shoulder": "LShoulderYawLink", "left_elbow": "LElbowYawLink", "left_wrist": "l_wrist",
    "right_shoulder": "RShoulderYawLink", "right_elbow": "RElbowYawLink", "right_wrist": "r_wrist",
}  # fmt: skip


def _cos(a: np.ndarray, b: np.ndarray) -> float:
    return float(a @ b / np.linalg.norm(a) / np.linalg.norm(b))


def _bvh_excerpt(out: Path, start: int, stop: int) -> Path:
    """Frames [start, stop) of the CMU 131_01 walk as a BVH file of its own (header unchanged)."""
    lines = (DATA / "bvh_cmu" / "131_01.bvh").read_text().splitlines()
    motion = lines.index("MOTION")
    frames = lines[motion + 3 :][start:stop]
    out.write_text("\n".join([*lines[: motion + 1], f"Frames: {len(frames)}", lines[motion + 2], *frames]) + "\n")
    return out


def test_walkthrough_add_romeo(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("rwsdk_humanoids", reason="the humanoid template's plugins run on rwsdk-humanoids")
    urdf = _erd() / "romeo_description" / "urdf" / "romeo_small.urdf"
    assert "romeo" not in {ep.name for ep in metadata.entry_points(group="rwsdk.embodiments")}
    args = ["new", "embodiment", "romeo", "--kind", "humanoid", "--urdf", str(urdf), "--out", str(tmp_path / "out")]
    assert rwsdk_main([*args, "--maker", "Aldebaran Robotics"]) == 0
    dist = tmp_path / "out" / "rwsdk-romeo"
    robot = dist / "rwsdk_romeo" / "robots" / "romeo"
    text = (robot / "spec.toml").read_text()
    spec = tomllib.loads(text)
    assert spec["kind"] == "humanoid" and spec["dof"] == 31 and spec["maker"] == "Aldebaran Robotics"
    assert spec["kinematics"]["base_frame"] == "body" and spec["kinematics"]["torso_frame"] == "torso"
    assert {h: p["link"] for h, p in spec["body_map"].items()} == ROMEO_BODY
    assert spec["body_map"]["left_knee"]["parent"] == "left_hip" and spec["body_map"]["pelvis"]["weight"] == 5.0
    left, right = (np.array(spec["feet"][s]["corners"]) for s in ("left", "right"))
    assert spec["feet"]["left"]["frame"] == "l_ankle" and spec["feet"]["right"]["frame"] == "r_ankle"
    np.testing.assert_allclose(left * [1, -1, 1], right[[1, 0, 3, 2]], atol=1e-4)  # mirror images
    assert left[:, 2] == pytest.approx(-0.0675, abs=1e-3)  # the foot mesh's bottom, 67.5 mm below the ankle
    assert left[:, 0].min() < -0.05 and left[:, 0].max() > 0.12 and np.ptp(left[:, 1]) > 0.1  # a 24 x 13 cm sole
    toe = spec["body_map"]["left_toe"]["offset"]
    assert left[:, 0].min() < toe[0] < left[:, 0].max() and toe[2] > left[0, 2]
    assert spec["licence"] == "TODO: fill in" and spec["model"]["upstream"] == "TODO: fill in"
    assert len(list((robot / "model").rglob("*.dae"))) + len(list((robot / "model").rglob("*.stl"))) == 40

    site = tmp_path / "site"
    _, doc = install_and_check(dist, site, "romeo")
    assert "31 dof" in next(r["reason"] for r in doc["reports"][0]["results"] if r["check"] == "embodiment.spec_valid")

    # the installed plugin retargets a real BVH walk: frames 500-800 (2.5 s at 120 Hz, walking) of CMU 131_01
    demo = rwsdk.canonicalize(rwsdk.load_demo(_bvh_excerpt(tmp_path / "walk.bvh", 500, 800), reader="bvh"))[0]
    monkeypatch.syspath_prepend(str(site))  # importable for this test only: later tests do not see the plugin
    romeo = rwsdk.get_embodiment("romeo", registry=Registry(paths=[str(site)]))
    traj = romeo.retarget(demo)
    lo, hi = romeo.joint_limits()
    assert traj.q.shape == (300, 31 + 7) and np.isfinite(traj.q).all() and not traj.limit_violation.any()
    assert ((traj.q[:, :31] >= lo - 1e-9) & (traj.q[:, :31] <= hi + 1e-9)).all()
    np.testing.assert_allclose(np.linalg.norm(traj.q[:, -4:], axis=1), 1.0, atol=1e-9)
    contact = np.array(traj.metadata["contact"])
    assert contact.any(axis=1).all() and (~contact).any(axis=1).all()  # each foot both stands and swings
    m = traj.metadata["humanoid_metrics"]
    assert m["foot_sliding_max_m"] < 0.01 and m["max_ground_penetration_m"] < 0.005 and m["keypoint_error_mean_m"] < 0.25
    base = traj.q[:, -7:]
    R = Rotation.from_quat(base[:, 3:], scalar_first=True).as_matrix()
    assert (R[:, 2, 2] > 0.8).all() and (base[:, 2] - traj.metadata["floor_z"] > 0.4).all()  # upright, pelvis up
    human, robot_travel = demo.body.joint("Hips")[[0, -1], :2], base[-1, :2] - base[0, :2]
    human_travel = human[1] - human[0]  # the walk: 2.3 m; Romeo walks it in its proportions (leg scale 0.78)
    assert np.linalg.norm(robot_travel) == pytest.approx(traj.metadata["scales"]["leg"] * np.linalg.norm(human_travel), rel=0.15)
    heading = R[:, :2, 0].mean(axis=0)  # the base's x axis: Romeo walks forward along the human's path
    assert _cos(robot_travel, human_travel) > 0.95 and _cos(heading, robot_travel) > 0.9

    installed = site / "rwsdk_romeo" / "robots" / "romeo"
    lic = [f for f in metadata.distribution("example-robot-data").files or [] if f.name == "LICENSE"]
    text = text.replace('licence = "TODO: fill in"', 'licence = "BSD-2-Clause"')
    text = text.replace(
        'upstream = "TODO: fill in"', 'upstream = "https://github.com/laas/romeo (romeo_description), via example-robot-data"'
    )
    out = finish_walkthrough("romeo", site, (robot, installed), text, lic[0].locate().read_text(), dist, tmp_path)
    assert "3 passed" in out


def test_humanoid_scan_finds_the_first_party_g1_links() -> None:
    """The scan of the G1 URDF (example-robot-data) names the links the hand-written rwsdk-humanoids G1 spec names."""
    humanoids = pytest.importorskip("rwsdk_humanoids")
    from rwsdk.embodiments import load_spec
    from rwsdk.templates.humanoid_scan import scan_humanoid
    from rwsdk.templates.urdf_scan import parse_urdf, resolve_mesh

    first = load_spec(humanoids.robots_dir() / "g1")
    urdf = _erd() / "g1_description" / "urdf" / "g1_29dof_rev_1_0.urdf"
    share = [_erd().parent.parent]
    scan = scan_humanoid(parse_urdf(urdf.read_text(), urdf), urdf, lambda u: resolve_mesh(u, urdf.parent, share, urdf)[0])
    assert (scan.pelvis, scan.torso, len(scan.joints)) == (first.base_frame, first.torso_frame, first.dof)
    assert {h: link for h, (link, _) in scan.points.items()} == {p.human: p.link for p in first.body_map}
    for foot in first.feet:  # the sole from the foot's collision spheres: within 1 cm of the spec's corners
        assert scan.feet[foot.side].frame == foot.frame
        np.testing.assert_allclose(scan.feet[foot.side].corners, foot.corners, atol=0.011)


def _one_armed(tmp_path: Path) -> Path:
    """example-robot-data's simple_humanoid with its left arm cut off (the scan cannot find a left shoulder)."""
    robot = ET.fromstring((_erd() / "simple_humanoid_description" / "urdf" / "simple_humanoid.urdf").read_text())
    arm = {
        lk.get("name") for lk in robot.findall("link") if str(lk.get("name")).startswith("LARM") or lk.get("name") == "l_wrist"
    }
    for el in list(robot):
        child = el.find("child")
        if el.get("name") in arm or (child is not None and child.get("link") in arm):
            robot.remove(el)
    path = tmp_path / "urdf" / "one_armed.urdf"
    path.parent.mkdir()
    path.write_text(ET.tostring(robot, encoding="unicode"))
    return path


def test_humanoid_placeholders_stop_the_plugin_until_filled(tmp_path: Path) -> None:
    pytest.importorskip("rwsdk_humanoids")
    from rwsdk.templates import new_embodiment

    dest = new_embodiment("onearm", _one_armed(tmp_path), tmp_path / "out", kind="humanoid", package_dirs=[_erd().parent.parent])
    robot = dest / "rwsdk_onearm" / "robots" / "onearm"
    spec = tomllib.loads((robot / "spec.toml").read_text())
    todo = [h for h, p in spec["body_map"].items() if p["link"] == "TODO: fill in"]
    assert todo == ["left_shoulder", "left_elbow", "left_wrist"] and spec["body_map"]["right_wrist"]["link"] == "r_wrist"
    assert spec["feet"]["left"]["corners"][0] == [-0.05, 0.05, 0.0]  # no foot geometry: the documented default sole
    assert "`[body_map].left_shoulder.link`" in (robot / "README.md").read_text()
    site = tmp_path / "site"
    _install(dest, site)
    code, doc = _check("onearm", site)
    assert code == 1 and "[body_map].left_shoulder.link, [body_map].left_elbow.link" in doc["reports"][0]["error"], doc


def test_humanoid_template_refusals(tmp_path: Path) -> None:
    from rwsdk.templates import new_embodiment

    romeo = _erd() / "romeo_description" / "urdf" / "romeo_small.urdf"
    with pytest.raises(ValidationError, match="ee-frame"):
        new_embodiment("romeo", romeo, tmp_path, kind="humanoid", ee_frame="l_wrist")
    with pytest.raises(ValidationError, match="only with --kind hand"):
        new_embodiment("romeo", romeo, tmp_path, kind="humanoid", side="left")
    with pytest.raises(FileFormatError, match="REP 103"):  # iCub's root frame has x backward, y right
        new_embodiment("icub", _erd() / "icub_description" / "robots" / "icub_reduced.urdf", tmp_path, kind="humanoid")
    bad = tmp_path / "urdf" / "continuous.urdf"
    bad.parent.mkdir()
    bad.write_text(romeo.read_text().replace('name="NeckYaw" type="revolute"', 'name="NeckYaw" type="continuous"'))
    with pytest.raises(FileFormatError, match=r"NeckYaw \(continuous\)"):
        new_embodiment("romeo", bad, tmp_path, kind="humanoid", package_dirs=[_erd().parent.parent])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["urdf"]  # failed runs left nothing behind
