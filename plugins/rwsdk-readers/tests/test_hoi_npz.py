"""The ``hoi_npz`` reader on the bundled real TACO take, on its joints-form rewrite, and on malformed variants."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import trimesh
from rwsdk_readers._mano_keypoints import MEDIAPIPE_FROM_MANO, keypoints_from_mano_verts
from rwsdk_readers.hoi_npz import R_ZUP_FROM, HoiNpzReader

import rwsdk
from rwsdk.conventions import FINGERTIPS
from rwsdk.embodiments.hand.wrist import in_wrist_frame
from rwsdk.errors import FileFormatError, ValidationError

DATA = Path(__file__).resolve().parent / "data" / "hoi_taco"
TAKE = DATA / "taco_20231104_010.npz"
READER = HoiNpzReader()


@pytest.fixture(scope="module")
def take() -> dict[str, np.ndarray]:
    with np.load(TAKE, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


@pytest.fixture(scope="module")
def demo():
    return rwsdk.load_demo(TAKE)


def write(folder: Path, arrays: dict[str, np.ndarray], name: str = "take.npz", mesh: bool = True) -> Path:
    """``arrays`` as an npz in ``folder``, with the roller mesh beside it (the relative mesh path resolves)."""
    folder.mkdir(parents=True, exist_ok=True)
    if mesh and not (folder / "roller.obj").exists():
        (folder / "roller.obj").write_bytes((DATA / "roller.obj").read_bytes())
    p = folder / name
    np.savez(p, **arrays)
    return p


def small(take: dict[str, np.ndarray], frames: int = 6) -> dict[str, np.ndarray]:
    """The first frames of the take, keys of the layout only (fast variants)."""
    out = {k: v for k, v in take.items() if k in ("fps", "up_axis", "object_names", "object_meshes")}
    out["right_mano_verts"] = take["right_mano_verts"][:frames]
    out["object_poses"] = take["object_poses"][:, :frames]
    return out


def tip_distances(demo) -> np.ndarray:
    """(T, 5) distance [m] of the five fingertips to the roller's surface."""
    hand, obj = demo.hand("right"), demo.objects[0]
    mesh = obj.load_mesh()
    tips = hand.keypoints[:, FINGERTIPS]
    local = np.einsum("tji,tkj->tki", obj.poses[:, :3, :3], tips - obj.poses[:, None, :3, 3])
    return np.array([trimesh.proximity.closest_point(mesh, p)[1] for p in local])


def test_real_take_loads(demo):
    assert demo.provenance["reader"] == "hoi_npz"
    assert demo.num_frames == 135 and demo.fps == pytest.approx(30.0) and demo.frame == "world"
    assert [h.side for h in demo.hands] == ["right"] and demo.hand("right").num_valid == 135
    (obj,) = demo.objects
    assert obj.name == "roller" and Path(obj.mesh) == (DATA / "roller.obj").resolve()
    assert len(obj.load_mesh().vertices) == 1000
    assert demo.provenance["license"].startswith("TACO") and "LICENSE" in demo.provenance["license"]
    assert demo.provenance["hand_forms"] == {"right": "mano_verts"}
    hand = demo.hand("right")
    assert hand.mano_pose.shape == (135, 48) and hand.mano_betas.shape == (10,)
    # wrist_pose is the rwsdk wrist frame of the keypoints: wrist at the origin, middle MCP on +z
    local = in_wrist_frame(hand.keypoints, hand.wrist_pose)
    np.testing.assert_allclose(local[:, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(local[:, 9, :2], 0.0, atol=1e-9)
    assert np.all(local[:, 9, 2] > 0.05)


def test_real_take_contact_and_motion(demo):
    d = tip_distances(demo)
    assert d[0].min() > 0.025  # the hand starts ~3 cm away
    grasp = slice(25, 111)
    assert np.all(d[grasp].min(axis=1) < 0.01)  # some fingertip touches on every frame of the grasp
    assert np.all((d[grasp] < 0.02).sum(axis=1) >= 4)  # and at least four are within 2 cm
    pos = demo.objects[0].positions
    assert np.linalg.norm(pos - pos[0], axis=1).max() == pytest.approx(0.221, abs=0.005)
    assert np.ptp(pos[:, 2]) > 0.05  # lifted (z is up)


def test_joints_form_reads_back_identically(demo, take, tmp_path):
    kp_mp = keypoints_from_mano_verts(take["right_mano_verts"])
    mano = np.empty_like(kp_mp)
    mano[:, list(MEDIAPIPE_FROM_MANO)] = kp_mp  # MediaPipe -> MANO order: the inverse permutation
    arrays = {k: v for k, v in take.items() if not k.startswith("right_mano")}
    arrays["right_joints"] = mano
    back = READER.read(write(tmp_path, arrays))
    np.testing.assert_array_equal(back.hand("right").keypoints, demo.hand("right").keypoints)
    np.testing.assert_array_equal(back.hand("right").wrist_pose, demo.hand("right").wrist_pose)
    np.testing.assert_array_equal(back.objects[0].poses, demo.objects[0].poses)
    assert back.provenance["hand_forms"] == {"right": "joints"}


def test_mano_order_to_mediapipe_order():
    mano_names = ["wrist"] + [f"{f}{i}" for f in ("index", "middle", "pinky", "ring", "thumb") for i in (1, 2, 3)]
    mano_names += [f"{f}_tip" for f in ("thumb", "index", "middle", "ring", "pinky")]
    got = [mano_names[i] for i in MEDIAPIPE_FROM_MANO]
    assert got == ["wrist", "thumb1", "thumb2", "thumb3", "thumb_tip", "index1", "index2", "index3", "index_tip",
                   "middle1", "middle2", "middle3", "middle_tip", "ring1", "ring2", "ring3", "ring_tip",
                   "pinky1", "pinky2", "pinky3", "pinky_tip"]  # fmt: skip


@pytest.mark.parametrize("up", ["x", "y"])
def test_up_axis_turned_to_z(demo, take, tmp_path, up):
    R = R_ZUP_FROM[up]
    assert np.allclose(R @ np.eye(3)["xyz".index(up)], [0, 0, 1]) and np.isclose(np.linalg.det(R), 1.0)
    arrays = dict(take, up_axis=np.array(up))
    arrays["right_mano_verts"] = take["right_mano_verts"].astype(np.float64) @ R  # the file's world: R.T @ p
    lift = np.eye(4)
    lift[:3, :3] = R.T
    arrays["object_poses"] = lift @ take["object_poses"]
    back = READER.read(write(tmp_path, arrays))
    np.testing.assert_allclose(back.hand("right").keypoints, demo.hand("right").keypoints, atol=1e-6)
    np.testing.assert_allclose(back.objects[0].poses, demo.objects[0].poses, atol=1e-12)
    assert any(f"up_axis '{up}'" in c for c in back.provenance["conversions"])


def test_left_hand_is_the_mirror_image(demo, take, tmp_path):
    """A left MANO mesh is the right one mirrored, vertex for vertex: its keypoints are the mirrored keypoints."""
    M = np.diag([-1.0, 1.0, 1.0])
    arrays = {k: v for k, v in small(take).items() if not k.startswith("object")}
    arrays["left_mano_verts"] = arrays.pop("right_mano_verts") @ M
    hand = READER.read(write(tmp_path, arrays)).hand("left")
    np.testing.assert_allclose(hand.keypoints, demo.hand("right").keypoints[:6] @ M, atol=1e-6)
    R = hand.wrist_pose[:, :3, :3]
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-9)  # a proper frame, built for the left side


def test_mirror_image_meshes_are_noted(demo, take, tmp_path):
    """The bundled "right" mesh is a left hand's geometry (its fingers curl to -x of the right wrist frame, where
    its palmar vertices face): noted and warned, kept as read. Its mirror image, labelled right, is not noted."""
    assert len(demo.provenance["observations"]) == 1 and "mirror image of a right hand" in demo.provenance["observations"][0]
    with pytest.warns(UserWarning, match="mirror image of a right hand"):
        READER.read(TAKE)
    arrays = small(take)
    arrays["right_mano_verts"] = arrays["right_mano_verts"] @ np.diag([-1.0, 1.0, 1.0])
    arrays["object_poses"] = np.diag([-1.0, 1.0, 1.0, 1.0]) @ arrays["object_poses"] @ np.diag([-1.0, 1.0, 1.0, 1.0])
    assert READER.read(write(tmp_path, arrays)).provenance["observations"] == []


def test_valid_mask_allows_nan_on_invalid_frames(take, tmp_path):
    a = small(take)
    verts = a["right_mano_verts"].copy()
    verts[2] = np.nan
    a["right_mano_verts"], a["right_valid"] = verts, np.array([True, True, False, True, True, True])
    hand = READER.read(write(tmp_path, a)).hand("right")
    assert hand.num_valid == 5 and np.isnan(hand.keypoints[2]).all() and np.isfinite(hand.keypoints[[0, 1, 3]]).all()


def _mediapipe_ordered(verts: np.ndarray) -> np.ndarray:
    """The take's keypoints left in MediaPipe order, as if a converter forgot to reorder them to MANO order."""
    return keypoints_from_mano_verts(verts)


def _tilted(poses: np.ndarray) -> np.ndarray:
    p = poses.copy()
    p[0, 3, :3, :3] *= 1.01  # scaled, not a rotation
    return p


MALFORMED = {
    "fps zero": (lambda a: a.update(fps=np.array(0.0)), "fps"),
    "fps negative": (lambda a: a.update(fps=np.array(-30.0)), "fps"),
    "fps above 1 kHz": (lambda a: a.update(fps=np.array(5000.0)), "fps"),
    "fps nan": (lambda a: a.update(fps=np.array(np.nan)), "fps"),
    "fps a vector": (lambda a: a.update(fps=np.array([30.0, 30.0])), "fps"),
    "fps a string": (lambda a: a.update(fps=np.array("30")), "fps"),
    "fps missing": (lambda a: a.pop("fps"), "fps"),
    "up_axis unknown": (lambda a: a.update(up_axis=np.array("w")), "up_axis"),
    "up_axis negative": (lambda a: a.update(up_axis=np.array("-z")), "up_axis"),
    "up_axis missing": (lambda a: a.pop("up_axis"), "up_axis"),
    "verts wrong count": (lambda a: a.update(right_mano_verts=a["right_mano_verts"][:, :777]), "right_mano_verts"),
    "verts 2d": (lambda a: a.update(right_mano_verts=a["right_mano_verts"][:, :, :2]), "right_mano_verts"),
    "verts nan on a valid frame": (lambda a: a["right_mano_verts"].__setitem__((3, 5, 0), np.nan), "right_mano_verts"),
    "verts inf": (lambda a: a["right_mano_verts"].__setitem__((1, 0, 2), np.inf), "right_mano_verts"),
    "verts strings": (lambda a: a.update(right_mano_verts=a["right_mano_verts"].astype(str)), "right_mano_verts"),
    "verts in millimetres": (lambda a: a.update(right_mano_verts=a["right_mano_verts"] * 1000), "not a hand's in metres"),
    "joints in MediaPipe order": (
        lambda a: a.update(right_joints=_mediapipe_ordered(a.pop("right_mano_verts"))),
        "MANO joint order",
    ),
    "joints wrong count": (lambda a: a.update(left_joints=np.zeros((6, 20, 3))), "left_joints"),
    "left frames differ": (lambda a: a.update(left_joints=np.zeros((5, 21, 3))), "6 frames, expected 5, as left_joints"),
    "both forms": (lambda a: a.update(right_joints=np.zeros((6, 21, 3))), "right_joints and right_mano_verts"),
    "valid not bool": (lambda a: a.update(right_valid=np.ones(6)), "right_valid"),
    "valid wrong length": (lambda a: a.update(right_valid=np.ones(5, bool)), "right_valid"),
    "valid without a hand": (lambda a: a.update(left_valid=np.ones(6, bool)), "left_valid"),
    "no hand": (lambda a: a.pop("right_mano_verts"), "no hand"),
    "mano_pose wrong frames": (lambda a: a.update(right_mano_pose=np.zeros((5, 48))), "right_mano_pose"),
    "unknown key": (lambda a: a.update(rigth_joints=np.zeros((6, 21, 3))), "unknown keys"),
    "object poses wrong T": (lambda a: a.update(object_poses=a["object_poses"][:, :5]), "object_poses"),
    "object poses wrong K": (lambda a: a.update(object_poses=np.concatenate([a["object_poses"]] * 2)), "object_poses"),
    "object pose not rigid": (lambda a: a.update(object_poses=_tilted(a["object_poses"])), "object_poses[0]"),
    "object pose nan": (lambda a: a["object_poses"].__setitem__((0, 2, 0, 3), np.nan), "object_poses[0]"),
    "object names not strings": (lambda a: a.update(object_names=np.array([1])), "object_names"),
    "object names duplicate": (
        lambda a: a.update(object_names=np.array(["r", "r"]), object_poses=np.concatenate([a["object_poses"]] * 2)),
        "object_names",
    ),
    "object names missing": (lambda a: a.pop("object_names"), "object_names"),
    "object meshes wrong K": (lambda a: a.update(object_meshes=np.array(["roller.obj", "roller.obj"])), "object_meshes"),
    "mesh missing file": (lambda a: a.update(object_meshes=np.array(["nothing.obj"])), "object_meshes[0]"),
    "mesh escapes": (lambda a: a.update(object_meshes=np.array(["../roller.obj"])), "outside"),
    "mesh absolute": (lambda a: a.update(object_meshes=np.array([str(DATA / "roller.obj")])), "relative"),
}


@pytest.mark.parametrize("edit,needle", MALFORMED.values(), ids=MALFORMED.keys())
def test_malformed_key_is_a_typed_error_naming_it(take, tmp_path, edit, needle):
    a = {k: v.copy() for k, v in small(take).items()}
    edit(a)
    (tmp_path / "sub").mkdir()
    (tmp_path / "roller.obj").write_bytes((DATA / "roller.obj").read_bytes())  # what "../roller.obj" would reach
    p = write(tmp_path / "sub", a)
    with pytest.raises(FileFormatError, match=None) as info:
        READER.read(p)
    assert needle in str(info.value)


def test_mesh_symlink_out_of_the_folder_refused(take, tmp_path):
    outside = tmp_path / "outside.obj"
    outside.write_bytes((DATA / "roller.obj").read_bytes())
    folder = tmp_path / "take"
    folder.mkdir()
    os.symlink(outside, folder / "roller.obj")
    p = write(folder, small(take), mesh=False)
    with pytest.raises(FileFormatError, match="outside the file's folder"):
        READER.read(p)


def test_pickles_and_size_limits_refused(take, tmp_path, monkeypatch):
    a = small(take)
    a["object_names"] = np.array(["roller"], dtype=object)
    p = tmp_path / "obj.npz"
    np.savez(p, **a)
    with pytest.raises(FileFormatError, match="pickles"):
        READER.read(p)
    import rwsdk_readers._hoi_npz_layout as layout

    monkeypatch.setattr(layout, "MAX_FILE_BYTES", 1000)
    with pytest.raises(FileFormatError, match="over the hoi_npz limit"):
        READER.read(TAKE)


def test_special_files_refused_without_blocking(tmp_path):
    fifo = tmp_path / "take.npz"
    os.mkfifo(fifo)
    assert not READER.sniff(fifo)
    for p in (fifo, tmp_path, tmp_path / "missing.npz"):
        with pytest.raises(FileFormatError, match=r"regular file|no such file"):
            READER.read(p)


def test_options_checked():
    with pytest.raises(ValidationError, match="unknown"):
        READER.read(TAKE, fps=30)


def test_sniff(tmp_path, take):
    assert READER.sniff(TAKE)
    joints = write(tmp_path, {"fps": np.array(30.0), "up_axis": np.array("z"), "left_joints": np.zeros((2, 21, 3))})
    assert READER.sniff(joints)
    (tmp_path / "bad.npz").write_bytes(b"PK\x03\x04 not a zip")
    (tmp_path / "kp.npz").write_bytes(b"")
    np.savez(tmp_path / "mp.npz", keypoints=np.zeros((2, 21, 3)))
    np.savez(tmp_path / "nofps.npz", right_joints=np.zeros((2, 21, 3)))
    for p in ("bad.npz", "kp.npz", "mp.npz", "nofps.npz", "missing.npz"):
        assert not READER.sniff(tmp_path / p), p
    assert not READER.sniff(DATA / "roller.obj") and not READER.sniff(tmp_path)
    demo = READER.read(TAKE)
    native = rwsdk.save(demo, tmp_path / "native.npz")
    assert not READER.sniff(native)  # an rwsdk native file is not ours


@pytest.mark.parametrize("cut", [0, 10, 100, 5000, 600_000, 1_176_000])
def test_truncated_files_are_typed_errors(tmp_path, cut):
    p = tmp_path / "cut.npz"
    p.write_bytes(TAKE.read_bytes()[:cut])
    with pytest.raises(FileFormatError):
        READER.read(p)
