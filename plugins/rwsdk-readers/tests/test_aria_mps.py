"""AriaMpsReader on the real MPS sample CSVs and on variants written here."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from rwsdk_readers.aria_mps import AriaMpsReader
from scipy.spatial.transform import Rotation

import rwsdk
from rwsdk.errors import FileFormatError, ValidationError
from rwsdk.inspect import summarize

REPO = Path(__file__).resolve().parents[3]
DATA = REPO / "tests" / "data" / "aria_mps"
RESULTS = ("hand_tracking_results_v1.csv", "hand_tracking_results_v2.csv")
WRIST_PALM = ("wrist_and_palm_poses.csv", "wrist_and_palm_poses_v2.csv")
LEFT_VALID = [True, True, True, False, False, False, False, False]
RIGHT_VALID = [False, True, True, False, True, False, False, False]


def table(name: str) -> tuple[list[str], np.ndarray]:
    with (DATA / name).open(newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


def col(header: list[str], values: np.ndarray, *names: str) -> np.ndarray:
    return values[:, [header.index(n) for n in names]]


def lines(name: str) -> list[str]:
    return (DATA / name).read_text().splitlines()


def write(tmp_path: Path, rows: list[str], name: str = "hand_tracking_results.csv") -> Path:
    p = tmp_path / name
    p.write_text("\n".join(rows) + "\n")
    return p


def set_field(rows: list[str], line: int, column: str, value: str) -> list[str]:
    """Copy of ``rows`` with one field replaced (``line`` 1-based, as in error messages)."""
    rows = list(rows)
    header = rows[0].split(",")
    fields = rows[line - 1].split(",")
    fields[header.index(column)] = value
    rows[line - 1] = ",".join(fields)
    return rows


@pytest.mark.parametrize("name", RESULTS)
def test_results_validity_and_landmark_map(name):
    demo = AriaMpsReader().read(DATA / name)
    header, values = table(name)
    assert demo.num_frames == 8 and demo.frame == "camera" and demo.camera is None
    np.testing.assert_allclose(demo.timestamps, values[:, 0] * 1e-6)
    assert demo.timestamps[0] == pytest.approx(1762.609162)
    for side, expect in (("left", LEFT_VALID), ("right", RIGHT_VALID)):
        hand = demo.hand(side)
        assert hand.valid.tolist() == expect
        v = hand.valid
        assert np.isnan(hand.keypoints[~v]).all() and np.isnan(hand.wrist_pose[~v]).all()  # never the file's zeros
        assert np.all(hand.confidence[~v] == 0.0) and np.all(hand.confidence[v] > 0.99)
        for mp_index, aria_index in ((0, 5), (2, 6), (3, 7), (4, 0), (5, 8), (8, 1), (12, 2), (16, 3), (17, 17), (20, 4)):
            landmark = col(header, values, *(f"t{a}_{side}_landmark_{aria_index}_device" for a in "xyz"))[v]
            np.testing.assert_array_equal(hand.keypoints[v, mp_index], landmark)
        assert (
            np.isnan(hand.keypoints[:, 1]).all()
            and not hand.keypoint_valid[:, 1].any()
            and hand.keypoint_valid[:, [0, *range(2, 21)]].all()
        )
        t = col(header, values, *(f"t{a}_{side}_device_wrist" for a in "xyz"))[v]
        q_xyzw = col(header, values, *(f"q{a}_{side}_device_wrist" for a in "xyzw"))[v]
        np.testing.assert_array_equal(hand.wrist_pose[v, :3, 3], t)
        np.testing.assert_allclose(hand.wrist_pose[v, :3, :3], Rotation.from_quat(q_xyzw).as_matrix(), atol=1e-6)
        np.testing.assert_allclose(hand.keypoints[v, 0], t, atol=1e-9)  # MPS wrist landmark = wrist pose origin
        # thumb MCP (Aria "thumb intermediate") sits 7-9 cm from the wrist; a CMC would be 3-4 cm
        assert np.all(np.abs(np.linalg.norm(hand.keypoints[v, 2] - hand.keypoints[v, 0], axis=-1) - 0.08) < 0.01)
    prov = demo.provenance
    assert prov["quaternion_order_read"].startswith("xyzw") and "Apache" in prov["license"]
    assert prov["valid_frames"] == {"left": 3, "right": 3} and prov["landmark_map"]["thumb_cmc"] is None
    assert any("xyzw -> wxyz" in c for c in prov["conversions"]) and prov["mps_summary"]["version"] == "1.2.3"


def test_v1_and_v2_results_agree():
    a, b = (AriaMpsReader().read(DATA / n) for n in RESULTS)
    for side in ("left", "right"):
        np.testing.assert_array_equal(a.hand(side).keypoints, b.hand(side).keypoints)
        np.testing.assert_array_equal(a.hand(side).wrist_pose, b.hand(side).wrist_pose)
    assert any("normals" in c for c in b.provenance["conversions"]) and not any(
        "normals" in c for c in a.provenance["conversions"]
    )


@pytest.mark.parametrize("name", WRIST_PALM)
def test_wrist_and_palm_files(name):
    demo = rwsdk.load_demo(DATA / name)
    info = summarize(demo)
    assert info["frames"] == 122 and info["frame"] == "camera"
    assert {h["side"]: h["valid_frames"] for h in info["hands"]} == {"left": 0, "right": 6}
    header, values = table(name)
    right = demo.hand("right")
    assert right.wrist_pose is None
    assert right.keypoint_valid[:, 0].all() and not right.keypoint_valid[:, 1:].any()
    rows = np.flatnonzero(right.valid)
    assert rows.tolist() == list(range(109, 115))
    np.testing.assert_array_equal(
        right.keypoints[rows, 0],
        col(header, values, "tx_right_wrist_device", "ty_right_wrist_device", "tz_right_wrist_device")[rows],
    )
    assert np.isnan(right.keypoints[~right.valid]).all() and np.isnan(demo.hand("left").keypoints).all()
    assert demo.fps == pytest.approx(10.0, abs=0.01)
    assert demo.provenance["file_kind"] == "wrist_and_palm_poses"


def test_folder_reads_the_full_results_and_round_trips(tmp_path):
    r = AriaMpsReader()
    assert r.sniff(DATA)
    demo = rwsdk.load_demo(DATA)
    assert demo.provenance["reader"] == "aria_mps" and demo.provenance["file"] == "hand_tracking_results_v2.csv"
    back = rwsdk.load(rwsdk.save(demo, tmp_path / "a.npz"))
    np.testing.assert_array_equal(back.hand("left").wrist_pose, demo.hand("left").wrist_pose)
    assert back.frame == "camera" and back.provenance["landmark_map"] == demo.provenance["landmark_map"]


def test_one_hand_and_other_lengths(tmp_path):
    rows = [r.split(",") for r in lines(RESULTS[0])]
    keep = [i for i, n in enumerate(rows[0]) if "left" not in n]
    only_right = [",".join(r[i] for i in keep) for r in rows]
    demo = AriaMpsReader().read(write(tmp_path, only_right[:6]))
    assert [h.side for h in demo.hands] == ["right"] and demo.num_frames == 5
    assert demo.hand("right").valid.tolist() == RIGHT_VALID[:5]
    one_row = AriaMpsReader().read(
        write(tmp_path, lines(WRIST_PALM[0])[:1] + lines(WRIST_PALM[0])[110:111], "wrist_and_palm_poses.csv")
    )
    assert one_row.num_frames == 1 and one_row.hand("right").num_valid == 1


def test_nan_on_an_invalid_row_is_fine(tmp_path):
    rows = set_field(lines(RESULTS[0]), 5, "tx_left_landmark_3_device", "nan")  # line 5: left not tracked
    demo = AriaMpsReader().read(write(tmp_path, rows))
    assert demo.hand("left").valid.tolist() == LEFT_VALID


def test_small_quaternion_rounding_is_renormalised(tmp_path):
    rows = lines(RESULTS[0])
    header = rows[0].split(",")
    fields = rows[2].split(",")
    for a in "xyzw":
        i = header.index(f"q{a}_left_device_wrist")
        fields[i] = repr(float(fields[i]) * (1 + 5e-4))
    rows[2] = ",".join(fields)
    demo = AriaMpsReader().read(write(tmp_path, rows))
    assert any("5.00e-04" in c for c in demo.provenance["conversions"])
    R = demo.hand("left").wrist_pose[1, :3, :3]
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda r: r[:-1] + [r[-1][: len(r[-1]) // 2]], r"line 9: truncated line: \d+ fields, the header has 143"),
        (lambda r: r[:3] + [r[3] + ",0.5"] + r[4:], r"line 4: too many fields: 144 fields"),
        (
            lambda r: set_field(r, 3, "ty_left_landmark_12_device", "nan"),
            r"line 3, column 'ty_left_landmark_12_device': expected a finite number",
        ),
        (
            lambda r: set_field(r, 3, "qz_right_device_wrist", ""),
            r"line 3, column 'qz_right_device_wrist': expected a number, got ''",
        ),
        (
            lambda r: set_field(r, 6, "tx_right_landmark_0_device", "abc"),
            r"line 6, column 'tx_right_landmark_0_device': expected a number, got 'abc'",
        ),
        (lambda r: set_field(r, 4, "qw_left_device_wrist", "0.2"), r"line 4, columns .*qw_left_device_wrist.*: quaternion norm"),
        (
            lambda r: set_field(r, 2, "left_tracking_confidence", "1.5"),
            r"line 2, column 'left_tracking_confidence': expected a confidence <= 1",
        ),
        (lambda r: [r[0], r[2], r[1], *r[3:]], r"line 3, column 'tracking_timestamp_us': not strictly increasing"),
        (lambda r: r[1:], r"missing header: line 1 holds numbers"),
        (lambda r: r[:1], r"no data rows after the header"),
        (
            lambda r: [r[0].replace("tx_left_landmark_7_device", "tx_left_landmark_77_device"), *r[1:]],
            r"missing column 'tx_left_landmark_7_device'",
        ),
        (
            lambda r: [r[0].replace("left_tracking", "lft_tracking").replace("right_tracking", "rgt_tracking"), *r[1:]],
            r"no left_tracking_confidence or right_tracking_confidence",
        ),
    ],
    ids=[
        "truncated",
        "extra-field",
        "nan-valid-row",
        "empty-field",
        "garbage",
        "non-unit-quat",
        "confidence>1",
        "time-order",
        "no-header",
        "header-only",
        "missing-column",
        "no-confidence",
    ],
)
def test_malformed_results_name_line_and_column(tmp_path, edit, message):
    p = write(tmp_path, edit(lines(RESULTS[0])))
    with pytest.raises(FileFormatError, match=message):
        AriaMpsReader().read(p)


def test_sniff_is_cheap_and_safe(tmp_path):
    r = AriaMpsReader()
    for n in RESULTS + WRIST_PALM:
        assert r.sniff(DATA / n)
    assert not r.sniff(DATA / "summary.json") and not r.sniff(DATA / "LICENSE")
    assert not r.sniff(REPO / "tests" / "data" / "bvh_cmu" / "131_01.bvh")
    assert not r.sniff(write(tmp_path, ["a,b", "1,2"], "other.csv"))
    (tmp_path / "bin.csv").write_bytes(b"\xff\xfe\x00garbage")
    assert not r.sniff(tmp_path / "bin.csv") and not r.sniff(tmp_path / "nothing") and not r.sniff(tmp_path)
    with pytest.raises(FileFormatError, match="no MPS hand tracking CSV"):
        r.read(tmp_path)
    with pytest.raises(ValidationError, match="unknown"):
        r.read(DATA, side="left")
    assert "xyzw" in r.describe()["quaternion_order"]


@pytest.mark.parametrize("suffix", [".csv", ".CSV", ""])
def test_sniff_never_raises_on_random_bytes(tmp_path, suffix):
    rng = np.random.default_rng(13)
    for k in range(5):
        p = tmp_path / f"f{k}{suffix}"
        head = b"tracking_timestamp_us," if k % 2 else b""
        p.write_bytes(head + rng.integers(0, 256, size=int(rng.integers(0, 200)), dtype=np.uint8).tobytes())
        assert AriaMpsReader().sniff(p) is False
