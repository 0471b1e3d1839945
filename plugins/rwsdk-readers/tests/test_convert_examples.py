"""examples/convert_to_hoi_npz.py on tiny files written in each dataset's layout (a few frames of the real TACO
take re-expressed in it): every converter writes a file the ``hoi_npz`` reader reads back to the same hand and
object motion (no network, no MANO)."""

from __future__ import annotations

import pickle
import runpy
from pathlib import Path

import numpy as np
import pytest
import yaml
from rwsdk_readers._mano_keypoints import MEDIAPIPE_FROM_MANO, keypoints_from_mano_verts
from rwsdk_readers.hoi_npz import HoiNpzReader
from scipy.spatial.transform import Rotation

REPO = Path(__file__).resolve().parents[3]
DATA = Path(__file__).resolve().parent / "data" / "hoi_taco"
N = 5


@pytest.fixture(scope="module")
def convert():
    return runpy.run_path(str(REPO / "examples" / "convert_to_hoi_npz.py"))


@pytest.fixture(scope="module")
def take():
    with np.load(DATA / "taco_20231104_010.npz") as z:
        verts = z["right_mano_verts"][:N].astype(np.float64)
        poses = z["object_poses"][0, :N]
    return verts, poses, keypoints_from_mano_verts(verts)  # keypoints (N, 21, 3) MediaPipe order, z-up world


def mano(kp_mediapipe: np.ndarray) -> np.ndarray:
    out = np.empty_like(kp_mediapipe)
    out[:, list(MEDIAPIPE_FROM_MANO)] = kp_mediapipe
    return out


def check(out: Path, kp_zup: np.ndarray, poses_zup: np.ndarray, mesh: bool = True, atol: float = 1e-9):
    demo = HoiNpzReader().read(out)
    hand = demo.hand("right")
    np.testing.assert_allclose(hand.keypoints[hand.valid], kp_zup[hand.valid], atol=atol)
    np.testing.assert_allclose(demo.objects[0].poses, poses_zup, atol=atol)
    assert (demo.objects[0].mesh is not None) == mesh
    return demo


R_Y_FROM_Z = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])  # z-up world -> a y-up one


def lift(R: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    return T


def test_arctic(convert, take, tmp_path):
    verts, poses, kp = take
    seq = tmp_path / "s01" / "box_grab_01"
    seq.parent.mkdir()
    np.savez(seq.with_suffix(".verts.npz"), right=verts @ R_Y_FROM_Z.T)
    yposes = lift(R_Y_FROM_Z) @ poses
    rot = Rotation.from_matrix(yposes[:, :3, :3]).as_rotvec()
    np.save(seq.with_suffix(".object.npy"), np.hstack([np.zeros((N, 1)), rot, yposes[:, :3, 3] * 1000.0]))
    (tmp_path / "meta" / "box").mkdir(parents=True)
    (tmp_path / "meta" / "box" / "mesh.obj").write_bytes((DATA / "roller.obj").read_bytes())
    out = convert["from_arctic"](seq, tmp_path / "out" / "arctic.npz", tmp_path / "meta")
    check(out, kp, poses, atol=1e-6)


def test_dexycb(convert, take, tmp_path):
    _, poses, kp = take
    flip = np.diag([1.0, -1.0, -1.0])
    cam = tmp_path / "20200709-subject-01" / "20200709_141754" / "836212060125"
    cam.mkdir(parents=True)
    (cam.parent / "meta.yml").write_text(yaml.safe_dump({"ycb_ids": [14], "mano_sides": ["right"]}))
    for i in range(N):
        joints = (kp[i] @ flip.T)[None] if i != 2 else -np.ones((1, 21, 3))  # MediaPipe order, camera frame
        np.savez(cam / f"labels_{i:06d}.npz", joint_3d=joints, pose_y=(lift(flip) @ poses[i])[None, :3, :])
    (tmp_path / "models" / "025_mug").mkdir(parents=True)
    (tmp_path / "models" / "025_mug" / "textured_simple.obj").write_bytes((DATA / "roller.obj").read_bytes())
    out = convert["from_dexycb"](cam, tmp_path / "out" / "dexycb.npz", tmp_path / "models")
    # the camera frame turned y-up is read back as z-up: the same motion up to that fixed rotation
    R = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    demo = check(out, kp @ R.T, lift(R) @ poses)
    assert demo.hand("right").num_valid == N - 1 and demo.objects[0].name == "025_mug"


def test_ho3d(convert, take, tmp_path):
    _, poses, kp = take
    seq = tmp_path / "train" / "ABF10"
    (seq / "meta").mkdir(parents=True)
    yposes = lift(R_Y_FROM_Z) @ poses
    for i in range(N):
        meta = {
            "handJoints3D": mano(kp)[i] @ R_Y_FROM_Z.T,
            "objRot": Rotation.from_matrix(yposes[i, :3, :3]).as_rotvec()[:, None],
            "objTrans": yposes[i, :3, 3],
            "objName": "021_bleach_cleanser",
        }
        with (seq / "meta" / f"{i:04d}.pkl").open("wb") as fh:
            pickle.dump(meta, fh)
    out = convert["from_ho3d"](seq, tmp_path / "out" / "ho3d.npz")
    check(out, kp, poses, mesh=False, atol=1e-6)


def test_oakink2(convert, take, tmp_path):
    verts, poses, kp = take
    seq = tmp_path / "anno_preview" / "scene_01__A001"
    seq.parent.mkdir()
    frames = list(range(100, 100 + N))
    anno = {"mocap_frame_id_list": frames, "obj_list": ["O02@0039"], "obj_transf": {"O02@0039": dict(zip(frames, poses))}}
    with seq.with_suffix(".pkl").open("wb") as fh:
        pickle.dump(anno, fh)
    np.savez(seq.with_suffix(".verts.npz"), right=verts)
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "O02@0039.obj").write_bytes((DATA / "roller.obj").read_bytes())
    out = convert["from_oakink2"](seq, tmp_path / "out" / "oakink2.npz", tmp_path / "meshes")
    assert HoiNpzReader().read(out).fps == pytest.approx(120.0)
    check(out, kp, poses)


def test_grab(convert, take, tmp_path):
    verts, poses, kp = take
    seq = tmp_path / "grab" / "s1" / "mug_drink_1.npz"
    seq.parent.mkdir(parents=True)
    obj = {
        "params": {"transl": poses[:, :3, 3], "global_orient": Rotation.from_matrix(poses[:, :3, :3]).as_rotvec()},
        "object_mesh": "tools/object_meshes/contact_meshes/mug.ply",
    }
    np.savez(seq, framerate=np.array(120.0), object=np.array(obj, dtype=object))
    np.save(seq.with_suffix(".verts_rhand.npy"), verts)
    out = convert["from_grab"](seq, tmp_path / "out" / "grab.npz")
    demo = check(out, kp, poses, mesh=False, atol=1e-6)  # axis-angle round trip
    assert demo.fps == pytest.approx(120.0) and demo.objects[0].name == "mug"


def test_taco(convert, take, tmp_path):
    verts, poses, kp = take
    seq = tmp_path / "Object_Poses" / "(dust, roller, box)" / "20231104_010"
    seq.mkdir(parents=True)
    np.save(seq / "tool_042.npy", poses)
    np.save(seq / "right_hand.verts.npy", verts)
    import trimesh

    roller = trimesh.load(DATA / "roller.obj", force="mesh")
    roller.apply_scale(100.0)  # TACO's models are in centimetres
    (tmp_path / "object_models").mkdir()
    roller.export(tmp_path / "object_models" / "042_cm.obj")
    out = convert["from_taco"](seq, tmp_path / "out" / "taco.npz", tmp_path / "object_models")
    demo = check(out, kp, poses)
    mesh = demo.objects[0].load_mesh()
    np.testing.assert_allclose(mesh.bounds, trimesh.load(DATA / "roller.obj", force="mesh").bounds, atol=1e-6)


def test_cli_main(convert, take, tmp_path):
    verts, poses, kp = take
    seq = tmp_path / "s"
    seq.mkdir()
    np.save(seq / "tool_1.npy", poses)
    np.save(seq / "right_hand.verts.npy", verts)
    out = convert["main"](["taco", str(seq), str(tmp_path / "o" / "t.npz")])
    check(out, kp, poses, mesh=False)
