"""BvhReader on the real CMU 131_01.bvh and on small BVH files written here."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from rwsdk_readers.bvh import BvhReader

import rwsdk
from rwsdk.errors import FileFormatError, ValidationError

REPO = Path(__file__).resolve().parents[3]
CMU = REPO / "tests" / "data" / "bvh_cmu" / "131_01.bvh"

# y-up file coordinates -> z-up world: (x, y, z) -> (x, -z, y)
C = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])

SMALL = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Xrotation Yrotation Zrotation
    JOINT Head
    {
      OFFSET 0 5 0
      CHANNELS 6 Zposition Xposition Yposition Yrotation Xrotation Zrotation
      End Site
      {
        OFFSET 0 2 0
      }
    }
  }
  JOINT Leg
  {
    OFFSET 3 -4 0
    CHANNELS 1 Xrotation
    End Site { OFFSET 0 -6 0 }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
1 2 3 0 0 0  0 0 0  0 0 0 0 0 0  0
10 20 30 90 0 0  90 0 0  1 0 0 90 90 0  -90
"""

# Worked by hand (file units, y-up), Rz(90)(a,b,c)=(-b,a,c), Rx(90)(a,b,c)=(a,-c,b), Ry(90)(a,b,c)=(c,b,-a):
# frame 1: Hips (10,20,30), R_h=Rz90; Spine = Hips + Rz90 (0,10,0) = (0,20,30), R_s = Rz90 Rx90;
# Head = Spine + R_s ((0,5,0) + Zposition 1) = (1,20,35), R_head = R_s Ry90 Rx90;
# Head_End = Head + R_head (0,2,0) = (1,22,35); Leg = Hips + Rz90 (3,-4,0) = (14,23,30);
# Leg_End = Leg + Rz90 Rx(-90) (0,-6,0) = (14,23,36).
EXPECTED_FILE_UNITS = np.array(
    [
        [[1, 2, 3], [1, 12, 3], [1, 17, 3], [4, -2, 3], [1, 19, 3], [4, -8, 3]],
        [[10, 20, 30], [0, 20, 30], [1, 20, 35], [14, 23, 30], [1, 22, 35], [14, 23, 36]],
    ],
    dtype=float,
)


@pytest.fixture(scope="module")
def cmu() -> rwsdk.HOIDemo:
    return BvhReader().read(CMU, end_sites=True)


def write(tmp_path: Path, text: str, name: str = "x.bvh") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_hand_computed_forward_kinematics(tmp_path):
    demo = BvhReader().read(write(tmp_path, SMALL), units="cm", end_sites=True)
    body = demo.body
    assert body.joint_names == ("Hips", "Spine", "Head", "Leg", "Head_End", "Leg_End")
    assert body.parents == (-1, 0, 1, 0, 2, 3)
    np.testing.assert_allclose(body.positions, EXPECTED_FILE_UNITS @ C.T * 0.01, atol=1e-12)
    np.testing.assert_allclose(demo.timestamps, [0.0, 0.5])
    Rz90 = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])
    np.testing.assert_allclose(body.root_pose[1, :3, :3], C @ Rz90, atol=1e-12)
    np.testing.assert_allclose(body.root_pose[1, :3, 3], [0.1, -0.3, 0.2], atol=1e-12)
    assert demo.frame == "world" and demo.provenance["units_decision"] == "units='cm' given"


def test_end_sites_dropped_by_default_and_z_up_option(tmp_path):
    p = write(tmp_path, SMALL)
    demo = BvhReader().read(p, units="m")
    assert demo.body.joint_names == ("Hips", "Spine", "Head", "Leg")
    np.testing.assert_allclose(demo.body.positions, EXPECTED_FILE_UNITS[:, :4] @ C.T, atol=1e-12)
    as_z_up = BvhReader().read(p, units="m", up_axis="z")
    np.testing.assert_allclose(as_z_up.body.positions, EXPECTED_FILE_UNITS[:, :4], atol=1e-12)


@pytest.mark.parametrize(
    ("scale", "unit"), [(1.0, "cmu"), (170 / 27, "cm"), (1.7 / 27, "m"), (1700 / 27, "mm"), (67 / 27, "inch")]
)
def test_auto_units_from_rest_height(tmp_path, scale, unit):
    # rest height of SMALL with end sites: from Leg_End (y=-10) to Head_End (y=17) = 27 file units
    def scaled(m: re.Match) -> str:
        return "OFFSET " + " ".join(str(float(v) * scale) for v in m.groups())

    text = re.sub(r"OFFSET (\S+) (\S+) (\S+)", scaled, SMALL)
    demo = BvhReader().read(write(tmp_path, text))
    assert demo.provenance["units_decision"].startswith(f"auto: rest-pose height {27 * scale:.4g}")
    assert f"with {unit!r}" in demo.provenance["units_decision"]
    height = np.ptp(BvhReader().read(write(tmp_path, text, "y.bvh"), end_sites=True).body.positions[0, :, 2])
    assert 1.2 <= height <= 2.3


def test_auto_units_refuse_a_non_human_height(tmp_path):
    text = SMALL.replace("OFFSET 0 10 0", "OFFSET 0 400 0")
    with pytest.raises(ValidationError, match="units"):
        BvhReader().read(write(tmp_path, text))
    assert BvhReader().read(write(tmp_path, text, "y.bvh"), units="mm").body.num_frames == 2


def test_cmu_sample_counts(cmu):
    body = cmu.body
    assert cmu.num_frames == body.num_frames == 994
    assert len(body.joint_names) == 31 + 7 and cmu.provenance["joints"] == 38
    assert BvhReader().read(CMU).body.positions.shape == (994, 31, 3)
    assert cmu.fps == pytest.approx(120.0, abs=1e-2)
    assert cmu.timestamps[1] == pytest.approx(0.0083333)
    assert "with 'cmu'" in cmu.provenance["units_decision"]
    assert "MIT" in cmu.provenance["license"]


def test_cmu_body_is_a_standing_walking_person(cmu):
    p = cmu.body.positions
    height = np.ptp(p[0, :, 2])  # toe tips to head top, first frame
    assert 1.4 <= height <= 2.0
    assert abs(p[:, :, 2].min()) < 0.05  # the lowest point (a toe tip) touches the floor z = 0
    assert np.all(p[:, :, 2].min(axis=1) < 0.1)  # on every frame a foot is near the floor
    names = cmu.body.joint_names
    head, hips = names.index("Head"), names.index("Hips")
    assert np.all(p[:, head, 2] > p[:, hips, 2] + 0.2)  # upright all along: z is up
    lateral = p[:, names.index("LeftHip")] - p[:, names.index("RightHip")]
    forward = np.cross(lateral, [0.0, 0.0, 1.0]).mean(axis=0)
    travel = p[-1, hips] - p[0, hips]
    assert np.linalg.norm(travel[:2]) > 2.0
    assert travel[:2] @ forward[:2] / (np.linalg.norm(travel[:2]) * np.linalg.norm(forward[:2])) > 0.8


def test_cmu_bone_lengths_are_rigid(cmu):
    body = cmu.body
    p = body.positions
    for j, parent in enumerate(body.parents):
        if parent < 0:
            continue
        length = np.linalg.norm(p[:, j] - p[:, parent], axis=-1)
        np.testing.assert_allclose(length, length[0], atol=1e-9)
    np.testing.assert_allclose(body.root_pose[:, :3, 3], p[:, 0], atol=1e-12)


def test_shorter_variant_and_entry_point(tmp_path):
    lines = CMU.read_text().splitlines()
    m = lines.index("MOTION")
    short = lines[: m + 1] + ["Frames: 100", lines[m + 2]] + lines[m + 3 : m + 103]
    p = write(tmp_path, "\n".join(short) + "\n", "short.bvh")
    demo = rwsdk.load_demo(p)
    assert demo.provenance["reader"] == "bvh" and demo.num_frames == 100
    np.testing.assert_allclose(demo.body.positions, BvhReader().read(CMU).body.positions[:100], atol=1e-12)
    back = rwsdk.load(rwsdk.save(demo, tmp_path / "short.npz"))
    np.testing.assert_array_equal(back.body.positions, demo.body.positions)
    assert back.provenance["conversions"] == demo.provenance["conversions"]


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda s: s.rsplit("\n", 2)[0] + "\n", r"'Frames: 2' declared, 1 motion lines"),
        (lambda s: s.replace("-90\n", "-90 7\n"), r"line 31: 17 values, the hierarchy declares 16"),
        (lambda s: s.replace("10 20 30 90", "10 nan 30 90"), r"line 31, value 2 \(Hips.Yposition\): expected a finite"),
        (
            lambda s: s.replace("10 20 30 90", "10 abc 30 90"),
            r"line 31, value 2 \(Hips.Yposition\): expected a number, got 'abc'",
        ),
        (lambda s: s.replace("OFFSET 3 -4 0", "OFFSET 3 x 0"), r"line 22: OFFSET of 'Leg'"),
        (lambda s: s.replace("CHANNELS 1 Xrotation", "CHANNELS 1 Wrotation"), r"line 23: .*unknown channel 'Wrotation'"),
        (lambda s: s.replace("JOINT Leg", "JOINT Spine"), r"duplicate joint name 'Spine'"),
        (lambda s: s.split("MOTION")[0], r"no 'MOTION' line"),
        (lambda s: s.replace("HIERARCHY", "HIERARCHIE"), r"line 1: expected 'HIERARCHY'"),
        (lambda s: s.replace("Frame Time: 0.5", "Frame Time: 0"), r"Frame Time > 0"),
    ],
    ids=[
        "truncated",
        "extra-value",
        "nan",
        "garbage-value",
        "garbage-offset",
        "bad-channel",
        "duplicate-name",
        "no-motion",
        "no-hierarchy",
        "zero-dt",
    ],
)
def test_malformed_files_name_the_line(tmp_path, edit, message):
    with pytest.raises(FileFormatError, match=message):
        BvhReader().read(write(tmp_path, edit(SMALL)))


def test_sniff_and_options(tmp_path):
    r = BvhReader()
    assert r.sniff(CMU) and r.sniff(write(tmp_path, SMALL, "UPPER.BVH"))
    assert not r.sniff(write(tmp_path, "a,b\n1,2\n", "x.csv"))
    assert not r.sniff(write(tmp_path, "not a bvh", "fake.bvh"))
    assert not r.sniff(tmp_path) and not r.sniff(tmp_path / "missing.bvh")
    (tmp_path / "bin.bvh").write_bytes(b"\x00\xff" * 10)
    assert not r.sniff(tmp_path / "bin.bvh")
    with pytest.raises(ValidationError, match="unknown"):
        r.read(CMU, unit="cm")
    with pytest.raises(ValidationError, match="up_axis"):
        r.read(CMU, up_axis="x")
    assert set(r.describe()) >= {"quaternion_order", "frame", "conversions"}


def test_two_roots(tmp_path):
    text = SMALL.replace("MOTION", "ROOT Prop\n{\n  OFFSET 5 0 0\n  CHANNELS 3 Xposition Yposition Zposition\n}\nMOTION")
    text = text.replace("0  0 0 0 0 0 0  0\n", "0  0 0 0 0 0 0  0  1 1 1\n").replace("90 90 0  -90\n", "90 90 0  -90  0 0 2\n")
    body = BvhReader().read(write(tmp_path, text), units="m").body
    assert body.joint_names[-1] == "Prop" and body.parents == (-1, 0, 1, 0, -1)
    np.testing.assert_allclose(body.positions[:, 4], np.array([[6.0, 1, 1], [5, 0, 2]]) @ C.T, atol=1e-12)


@pytest.mark.parametrize("suffix", [".bvh", ".BVH", ".txt", ""])
def test_sniff_never_raises_on_random_bytes(tmp_path, suffix):
    rng = np.random.default_rng(11)
    for k in range(5):
        p = tmp_path / f"f{k}{suffix}"
        p.write_bytes(rng.integers(0, 256, size=int(rng.integers(0, 200)), dtype=np.uint8).tobytes())
        assert BvhReader().sniff(p) is False


def _with_reference_frame(tmp_path: Path) -> Path:
    """131_01.bvh with an ASF-style reference pose put first (root where frame 0's is, every rotation 0), as
    CMU's BVH conversions start."""
    text = CMU.read_text()
    head, motion = text.split("MOTION", 1)
    lines = motion.strip().splitlines()
    frames = int(lines[0].split(":")[1])
    first = lines[2].split()
    reference = " ".join(first[:3] + ["0"] * (len(first) - 3))
    body = "\n".join([f"Frames: {frames + 1}", lines[1], reference, *lines[2:]])
    out = tmp_path / "with_reference.bvh"
    out.write_text(head + "MOTION\n" + body + "\n")
    return out


def test_a_leading_reference_pose_is_dropped_and_said(tmp_path):
    path = _with_reference_frame(tmp_path)
    cmu = BvhReader().read(CMU)
    demo = BvhReader().read(path)
    assert demo.num_frames == cmu.num_frames
    assert demo.provenance["reference_frame"].startswith("frame 0 dropped")
    np.testing.assert_allclose(demo.body.positions, cmu.body.positions, atol=1e-12)
    np.testing.assert_allclose(demo.timestamps - demo.timestamps[0], cmu.timestamps, atol=1e-9)
    kept = BvhReader().read(path, reference_frame="keep")
    assert kept.num_frames == cmu.num_frames + 1 and "reference_frame='keep'" in kept.provenance["reference_frame"]
    assert cmu.provenance["reference_frame"] == "frame 0 kept"  # a real first frame stays
    with pytest.raises(ValidationError, match="reference_frame"):
        BvhReader().read(path, reference_frame="drop-always")
