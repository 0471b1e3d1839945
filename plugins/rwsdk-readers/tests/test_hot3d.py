"""HOT3D reader on the real excerpt in tests/data/hot3d: counts, frame, and UmeTrack kinematics."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from rwsdk_readers.hot3d import Hot3dReader
from rwsdk_readers.hot3d_umetrack import MEDIAPIPE_FROM_UMETRACK, bone_frames, mediapipe_keypoints, parse_skeleton
from scipy.spatial.transform import Rotation

import rwsdk
from rwsdk.conventions import HAND_KEYPOINT_NAMES, pose_from_quat_wxyz
from rwsdk.inspect import summarize
from rwsdk.plugins.registry import default_registry

DATA = Path(__file__).resolve().parents[3] / "tests" / "data" / "hot3d"
REC = DATA / "P0003_c701bd11"
PHALANGES = [(1, 2), (2, 3), (3, 4), (5, 6), (6, 7), (7, 8), (9, 10), (10, 11), (11, 12), (13, 14), (14, 15), (15, 16)]
PHALANGES += [(17, 18), (18, 19), (19, 20)]
TIPS, MCPS = [4, 8, 12, 16, 20], [5, 9, 13, 17]
FIRST = slice(None, None, 2)  # the files' rows at each capture instant's first timestamp (the RGB camera's)


@pytest.fixture(scope="module")
def demo() -> rwsdk.HOIDemo:
    return rwsdk.load_demo(REC, reader="hot3d")


@pytest.fixture(scope="module")
def skeleton():
    path = REC / "umetrack_hand_user_profile.json"
    return parse_skeleton(path, json.loads(path.read_text()))


def raw_hands() -> dict[str, dict[str, np.ndarray]]:
    """The jsonl read independently: hand id -> t (T, 3), q (T, 4), angles (T, 22)."""
    lines = [json.loads(x) for x in (REC / "umetrack_hand_pose_trajectory.jsonl").read_text().splitlines()]
    out = {}
    for hid in "01":
        poses = [ln["hand_poses"][hid] for ln in lines]
        out[hid] = {
            "t": np.array([p["wrist_xform"]["t_xyz"] for p in poses]),
            "q": np.array([p["wrist_xform"]["q_wxyz"] for p in poses]),
            "angles": np.array([p["joint_angles"] for p in poses]),
            "ns": np.array([ln["timestamp_ns"] for ln in lines]),
        }
    return out


def test_registered_and_sniffs(tmp_path: Path) -> None:
    reader = default_registry().get("reader", "hot3d")
    assert reader.name == "hot3d"
    assert reader.sniff(REC)
    assert not reader.sniff(DATA / "object_library")
    assert reader.sniff(REC / "dynamic_objects.csv")  # a file of a recording means its folder
    assert not reader.sniff(REC / "headset_trajectory.csv")
    assert reader.sniff(DATA)  # a dataset folder holding exactly one recording
    assert not reader.sniff(tmp_path / "missing")
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "dynamic_objects.csv").write_text("")
    assert reader.sniff(tmp_path)
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "dynamic_objects.csv").write_text("")
    assert not reader.sniff(tmp_path)  # two recordings: ambiguous, the user names one
    assert reader.sniff(tmp_path / "a")
    d = Hot3dReader().describe()
    assert d["quaternion_order_read"].startswith("wxyz") and "z up" in d["frame_read"]


def test_counts_names_meshes_and_provenance(demo: rwsdk.HOIDemo) -> None:
    assert demo.num_frames == 34 and demo.frame == "world"
    assert [(h.side, h.num_valid) for h in demo.hands] == [("left", 34), ("right", 34)]
    assert sorted(o.name for o in demo.objects) == ["cellphone", "coffee_pot", "keyboard", "mouse", "mug_white", "puzzle_toy"]
    meshes = {o.name: o.mesh for o in demo.objects}
    # this copy omits puzzle_toy's 3.8 MB mesh (PROVENANCE.md); the source has none for mug and pot
    assert sorted(n for n, m in meshes.items() if m) == ["cellphone", "keyboard", "mouse"]
    assert Path(meshes["mouse"]) == (DATA / "object_library" / "265826671143948.glb").resolve()
    assert demo.object("mouse").uid == "265826671143948" and demo.object("mouse").tags == ("object", "dynamic", "rigid")
    assert all(int(o.valid.sum()) == 34 for o in demo.objects)
    p = demo.provenance
    assert (p["dataset"], p["license"], p["quaternion_order_read"], p["headset"]) == ("HOT3D", "Apache-2.0", "wxyz", "Aria")
    assert "z up" in p["frame_read"] and p["object_library_source"] == "sibling of the recording"
    assert any(c.startswith("world: identity") for c in p["conversions"])
    ns = raw_hands()["0"]["ns"]
    assert demo.timestamps.dtype == np.float64 and np.array_equal(demo.timestamps, ns[FIRST] * 1e-9)
    assert demo.duration == pytest.approx((ns[-2] - ns[0]) * 1e-9)
    summary = json.loads(json.dumps(summarize(demo)))  # what `rwsdk inspect --json` prints, no str() fallback
    assert summary["frames"] == 34 and [h["valid_frames"] for h in summary["hands"]] == [34, 34]


def test_one_frame_per_capture_instant(demo: rwsdk.HOIDemo) -> None:
    """The files give every pose at the RGB camera's and, ~90 us later, the SLAM cameras' timestamp: one frame."""
    ns = raw_hands()["0"]["ns"]
    gaps = np.diff(ns)
    assert (gaps[0::2] < 100_000).all() and (gaps[1::2] > 33_000_000).all()  # the files' pairs
    steps = np.diff(demo.timestamps)
    assert steps.min() > 0.0333 and steps.max() < 0.0334  # 30 Hz, one frame per instant
    note = next(c for c in demo.provenance["conversions"] if "capture instants" in c)
    assert "68 distinct timestamps" in note and "into 34 capture instants" in note and "272 later samples" in note
    assert any(c.startswith("clock: 34 frames") for c in demo.provenance["conversions"])


def test_wrist_is_wrist_xform_exactly(demo: rwsdk.HOIDemo) -> None:
    raw = raw_hands()
    for hid, side in (("0", "left"), ("1", "right")):
        h = demo.hand(side)
        t, q = raw[hid]["t"][FIRST], raw[hid]["q"][FIRST]
        assert np.array_equal(h.keypoints[:, 0], t)
        np.testing.assert_allclose(h.wrist_pose, pose_from_quat_wxyz(t, q), atol=1e-15)
        assert np.linalg.det(h.wrist_pose[:, :3, :3]) == pytest.approx(np.ones(34))


def test_bone_lengths_look_like_a_hand_and_stay_constant(demo: rwsdk.HOIDemo, skeleton) -> None:
    rest = skeleton.landmark_rest
    lengths = {}
    for h in demo.hands:
        kp = h.keypoints
        bones = np.stack([np.linalg.norm(kp[:, a] - kp[:, b], axis=1) for a, b in PHALANGES], axis=1)
        assert bones.min() > 0.020 and bones.max() < 0.050, (h.side, bones.min(), bones.max())
        assert bones.std(axis=0).max() < 1e-5
        lengths[h.side] = bones.mean(axis=0)
        # the skinned phalanges keep the profile's rest lengths (index proximal: landmarks 8 -> 9)
        assert lengths[h.side][3] == pytest.approx(np.linalg.norm(rest[9] - rest[8]), abs=1e-5)
        assert lengths[h.side][11] == pytest.approx(np.linalg.norm(rest[3] - rest[16]), abs=1e-5)
        meta = np.linalg.norm(kp[:, MCPS] - kp[:, [0]], axis=2)
        assert meta.min() > 0.08 and meta.max() < 0.11  # wrist -> MCP, 8.5 to 10 cm on this profile
        tips = np.linalg.norm(kp[:, TIPS] - kp[:, [0]], axis=2)
        assert tips.min() > 0.09 and tips.max() < 0.20
        assert ((tips.max(axis=1) > 0.12) & (tips.max(axis=1) < 0.20)).all()
    np.testing.assert_allclose(lengths["left"], lengths["right"], atol=1e-6)  # mirror keeps lengths


def test_rest_pose_reproduces_profile_landmarks(skeleton) -> None:
    rng = np.random.default_rng(3)
    W = pose_from_quat_wxyz(rng.normal(size=(1, 3)), Rotation.random(1, random_state=4).as_quat(scalar_first=True))
    angles = np.zeros((1, skeleton.num_joints))
    order = np.array(MEDIAPIPE_FROM_UMETRACK)
    for right in (False, True):
        kp = mediapipe_keypoints(skeleton, angles, W, right)[0]
        local = (kp - W[0, :3, 3]) @ W[0, :3, :3]
        if right:
            local[:, 0] *= -1
        np.testing.assert_allclose(local[order >= 0], skeleton.landmark_rest[order[order >= 0]], atol=1e-12)
        np.testing.assert_allclose(local[1], skeleton.pivots[1], atol=1e-12)  # thumb_cmc: thumb hinge-1 pivot
        tips = np.linalg.norm(local[TIPS], axis=1)
        assert ((tips > 0.12) & (tips < 0.20)).all(), tips


def test_proximal_frame_origin_is_the_mcp_landmark(skeleton) -> None:
    """thumb_cmc is the thumb's proximal-frame origin; for the other digits that origin IS the MCP landmark."""
    rng = np.random.default_rng(7)
    lo, hi = skeleton.limits[:, 0], skeleton.limits[:, 1]
    angles = rng.uniform(lo, hi, size=(16, skeleton.num_joints))
    W = pose_from_quat_wxyz(rng.normal(size=(16, 3)), Rotation.random(16, random_state=8).as_quat(scalar_first=True))
    frames = bone_frames(skeleton, angles, W)
    kp = mediapipe_keypoints(skeleton, angles, W, right=False)
    for digit, mcp in zip(range(1, 5), MCPS):
        origin = frames[:, 2 + 3 * digit, :3] @ np.append(skeleton.pivots[4 * digit + 1], 1.0)
        np.testing.assert_allclose(origin, kp[:, mcp], atol=1e-6)


def test_hinge_rotates_children_about_its_world_axis(skeleton) -> None:
    """Only the index PIP hinge (joint 6) bent by 0.7 rad: DIP and tip turn by +0.7 rad about W * axis6."""
    W = pose_from_quat_wxyz(np.array([[0.1, -0.2, 0.3]]), Rotation.random(1, random_state=11).as_quat(scalar_first=True))
    zero = np.zeros((1, skeleton.num_joints))
    bent = zero.copy()
    bent[0, 6] = 0.7
    a = mediapipe_keypoints(skeleton, zero, W, right=False)[0]
    b = mediapipe_keypoints(skeleton, bent, W, right=False)[0]
    pivot = W[0, :3, :3] @ skeleton.pivots[6] + W[0, :3, 3]
    turn = Rotation.from_rotvec(W[0, :3, :3] @ skeleton.axes[6] * 0.7).as_matrix()
    np.testing.assert_allclose(b[[7, 8]], (a[[7, 8]] - pivot) @ turn.T + pivot, atol=1e-12)
    unmoved = [i for i in range(21) if i not in (7, 8)]
    np.testing.assert_allclose(b[unmoved], a[unmoved], atol=1e-15)
    assert HAND_KEYPOINT_NAMES[7] == "index_dip"
    # flexion is toward the palm: for the left-hand profile the palm faces -y of the wrist frame
    assert ((b[8] - a[8]) @ W[0, :3, 1]) < -0.01


def test_fingers_curl_toward_the_palm_of_each_side(demo: rwsdk.HOIDemo) -> None:
    """cross(index_mcp - wrist, pinky_mcp - wrist) points out of the palm of a right hand, out of the back of a left one."""
    for h, sign in ((demo.hand("left"), -1.0), (demo.hand("right"), 1.0)):
        kp = h.keypoints
        n = np.cross(kp[:, 5] - kp[:, 0], kp[:, 17] - kp[:, 0])
        curl = np.einsum("ti,ti->t", kp[:, [8, 12, 16, 20]].mean(1) - kp[:, MCPS].mean(1), n)
        assert (sign * curl > 0).all(), h.side


def headset_positions() -> np.ndarray:
    rows = list(csv.reader((REC / "headset_trajectory.csv").read_text().splitlines()))[1:]
    return np.array([[float(x) for x in r[2:5]] for r in rows])


def test_z_is_up_and_hand_0_is_on_the_headset_left(demo: rwsdk.HOIDemo) -> None:
    head = headset_positions()[FIRST]
    for o in demo.objects:
        assert (o.positions[:, 2] < head[:, 2] - 0.25).all(), o.name  # objects on a table below the head
    # meshes are y up; objects resting on the table keep their y axis along world +-z
    for name in ("mug_white", "keyboard", "mouse", "cellphone"):
        assert (np.abs(demo.object(name).poses[:, 2, 1]) > 0.99).all(), name
    left, right = demo.hand("left").keypoints[:, 0], demo.hand("right").keypoints[:, 0]
    forward = (left + right) / 2 - head
    forward[:, 2] = 0.0
    lateral = np.cross([0.0, 0.0, 1.0], forward)  # z up x forward = the viewer's left
    assert (np.einsum("ti,ti->t", left - right, lateral) > 0.1 * np.linalg.norm(forward, axis=1)).all()


def test_object_poses_are_the_csv_values(demo: rwsdk.HOIDemo) -> None:
    rows = [r for r in csv.reader((REC / "dynamic_objects.csv").read_text().splitlines()) if r[0] == "5462893327580"]
    vals = np.array([[float(x) for x in r[2:]] for r in rows])[FIRST]
    phone = demo.object("cellphone")
    np.testing.assert_array_equal(phone.positions, vals[:, :3])
    np.testing.assert_allclose(phone.poses[:, :3, :3], Rotation.from_quat(vals[:, 3:], scalar_first=True).as_matrix(), atol=1e-15)


def test_meshes_are_metric(demo: rwsdk.HOIDemo) -> None:
    extents = demo.object("cellphone").load_mesh().extents
    assert 0.13 < extents.max() < 0.17 and extents.min() < 0.015  # a phone: about 15 x 7 x 1 cm


def test_survives_native_save_and_load(demo: rwsdk.HOIDemo, tmp_path: Path) -> None:
    from rwsdk.io.native import load, save

    back = load(save(demo, tmp_path / "hot3d.npz"))
    assert np.array_equal(back.hand("right").keypoints, demo.hand("right").keypoints)
    assert np.array_equal(back.object("keyboard").poses, demo.object("keyboard").poses)
    assert back.provenance["conversions"] == demo.provenance["conversions"]
