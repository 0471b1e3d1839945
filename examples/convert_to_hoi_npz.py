"""Convert public MANO-based hand-object datasets to the ``hoi_npz`` layout (docs/readers/hoi_npz.md).

Run: ``python examples/convert_to_hoi_npz.py DATASET INPUT OUT.npz [--mesh-dir DIR]``, DATASET one of
arctic, dexycb, ho3d, oakink2, grab, taco; INPUT as each function below says. Then ``rwsdk inspect OUT.npz``.

Each converter reads a dataset's own files as their public documentation lays them out (what is not certain is
marked UNSURE here and in the docs: check it against your copy) and writes one take. Datasets that release MANO
*parameters* only (ARCTIC raw, GRAB, OakInk2, TACO) need the MANO model to pose a mesh; run their own tools to get
the posed vertices first (rwsdk never ships or runs MANO) and pass those. Datasets that release 3D joints (DexYCB,
HO3D) are converted without MANO. Meshes are copied next to OUT (the reader reads meshes only from the file's folder).
Pickles are the datasets' own format: unpickle only files you downloaded from them.
"""

from __future__ import annotations

import argparse
import pickle
import shutil
from pathlib import Path

import numpy as np
import yaml
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

# For each MediaPipe / OpenPose keypoint (the order manopth returns, used by DexYCB's joint_3d) its MANO joint.
MEDIAPIPE_FROM_MANO = (0, 13, 14, 15, 16, 1, 2, 3, 17, 4, 5, 6, 18, 10, 11, 12, 19, 7, 8, 9, 20)
R_FLIP_X = np.diag([1.0, -1.0, -1.0])  # 180 deg about x: an OpenCV camera (y down, z forward) -> y up, z backward


def mano_order(joints_mediapipe: NDArray[np.floating]) -> NDArray[np.float64]:
    """(T, 21, 3) in MediaPipe order -> MANO joint order (the inverse of ``MEDIAPIPE_FROM_MANO``)."""
    out = np.empty(np.shape(joints_mediapipe))
    out[:, list(MEDIAPIPE_FROM_MANO)] = joints_mediapipe
    return out


def pose(rotvec: NDArray[np.floating], trans: NDArray[np.floating]) -> NDArray[np.float64]:
    """(T, 4, 4) from axis-angle (T, 3) [rad] and translation (T, 3) [m]."""
    T = np.tile(np.eye(4), (len(trans), 1, 1))
    T[:, :3, :3] = Rotation.from_rotvec(np.asarray(rotvec, float).reshape(-1, 3)).as_matrix()
    T[:, :3, 3] = np.asarray(trans, float).reshape(-1, 3)
    return T


def write_hoi_npz(
    out: Path,
    fps: float,
    up_axis: str,
    hands: dict[str, NDArray[np.floating]],
    objects: dict[str, tuple[NDArray[np.floating], Path | None]] | None = None,
    valid: dict[str, NDArray[np.bool_]] | None = None,
) -> Path:
    """Write one take: ``hands`` maps ``"right_joints"`` / ``"left_mano_verts"``... to arrays; ``objects`` maps a name
    to (poses (T, 4, 4) object -> world, mesh file or None); meshes are copied beside ``out``."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    arrays: dict[str, np.ndarray] = {"fps": np.array(float(fps)), "up_axis": np.array(up_axis), **hands}
    for side, v in (valid or {}).items():
        arrays[f"{side}_valid"] = np.asarray(v, bool)
    if objects:
        arrays["object_names"] = np.array(list(objects))
        arrays["object_poses"] = np.stack([np.asarray(p, float) for p, _ in objects.values()])
        meshes = {name: m for name, (_, m) in objects.items()}
        if all(m is not None for m in meshes.values()):
            names = []
            for name, m in meshes.items():
                dst = out.parent / f"{name}{Path(m).suffix}"  # by object name: DexYCB's meshes share a file name
                if Path(m).resolve() != dst.resolve():
                    shutil.copyfile(m, dst)
                names.append(dst.name)
            arrays["object_meshes"] = np.array(names)
    np.savez_compressed(out, **arrays)
    return out


def from_arctic(seq: Path, out: Path, mesh_dir: Path | None = None, fps: float = 30.0) -> Path:
    """ARCTIC: ``{seq}.verts.npz`` (right / left (T, 778, 3) [m], world: the posed MANO vertices you produced with
    ARCTIC's MANO layer) + raw ``{seq}.object.npy`` (T, 7): articulation [rad], axis-angle (3), translation (3) [mm].
    The object's articulation is dropped (its base part only); mesh ``meta/object_vtemplates/{obj}/mesh.obj``.
    UNSURE: up axis (here ``"y"``), fps (30), the object translation unit (mm)."""
    name = seq.name.split("_")[0]
    with np.load(seq.with_suffix(".verts.npz")) as z:
        hands = {f"{s}_mano_verts": z[s] for s in ("right", "left") if s in z.files}
    obj = np.load(seq.with_suffix(".object.npy"))
    mesh = mesh_dir / name / "mesh.obj" if mesh_dir else None
    return write_hoi_npz(out, fps, "y", hands, {name: (pose(obj[:, 1:4], obj[:, 4:7] / 1000.0), mesh)})


def from_dexycb(seq: Path, out: Path, mesh_dir: Path | None = None, fps: float = 30.0) -> Path:
    """DexYCB: one camera folder of a sequence, ``labels_{i:06d}.npz`` with ``joint_3d`` (1, 21, 3) [m, camera,
    MediaPipe order, -1 where no hand] and ``pose_y`` (K, 3, 4) object -> camera; ``meta.yml`` beside the camera
    folders with ``ycb_ids``, ``mano_sides``; meshes ``models/{ycb name}/textured_simple.obj``. The camera frame is
    turned y-up (180 deg about x), which is up only if the camera is level. UNSURE: the ycb id -> name table."""
    meta = yaml.safe_load((seq.parent / "meta.yml").read_text())
    files = sorted(seq.glob("labels_*.npz"))
    labels = [np.load(f) for f in files]
    j = np.stack([lab["joint_3d"][0] for lab in labels])
    valid = ~np.all(j == -1, axis=(1, 2))
    j = np.where(valid[:, None, None], j @ R_FLIP_X.T, np.nan)
    side = meta["mano_sides"][0]
    lift = np.eye(4)
    lift[:3, :3] = R_FLIP_X
    objects = {}
    for k, ycb in enumerate(meta["ycb_ids"]):
        name = YCB_NAMES.get(int(ycb), f"ycb_{ycb}")
        poses = np.tile(np.eye(4), (len(labels), 1, 1))
        poses[:, :3, :] = np.stack([lab["pose_y"][k] for lab in labels])
        mesh = mesh_dir / name / "textured_simple.obj" if mesh_dir else None
        objects[name] = (lift @ poses, mesh)
    return write_hoi_npz(out, fps, "y", {f"{side}_joints": mano_order(j)}, objects, {side: valid})


YCB_NAMES = {
    1: "002_master_chef_can", 2: "003_cracker_box", 3: "004_sugar_box", 4: "005_tomato_soup_can",
    5: "006_mustard_bottle", 6: "007_tuna_fish_can", 7: "008_pudding_box", 8: "009_gelatin_box",
    9: "010_potted_meat_can", 10: "011_banana", 11: "019_pitcher_base", 12: "021_bleach_cleanser",
    13: "024_bowl", 14: "025_mug", 15: "035_power_drill", 16: "036_wood_block", 17: "037_scissors",
    18: "040_large_marker", 19: "051_large_clamp", 20: "052_extra_large_clamp", 21: "061_foam_brick",
}  # fmt: skip


def from_ho3d(seq: Path, out: Path, mesh_dir: Path | None = None, fps: float = 30.0) -> Path:
    """HO3D v3: ``{split}/{seq}/meta/{i:04d}.pkl`` dicts with ``handJoints3D`` (21, 3) [m, OpenGL camera: y up,
    z towards the viewer; None on unannotated frames], ``objRot`` (3,) axis-angle, ``objTrans`` (3,) [m], ``objName``;
    meshes ``models/{objName}/textured_simple.obj``. Right hand only. UNSURE: joint order (taken as MANO order,
    tips appended thumb..pinky), fps (30)."""
    metas = []
    for f in sorted((seq / "meta").glob("*.pkl")):
        with f.open("rb") as fh:
            metas.append(pickle.load(fh))  # the dataset's own format; see the module docstring
    valid = np.array([m.get("handJoints3D") is not None for m in metas])
    j = np.stack([np.asarray(m["handJoints3D"], float) if ok else np.full((21, 3), np.nan) for m, ok in zip(metas, valid)])
    name = str(metas[0]["objName"])
    poses = pose(np.stack([np.ravel(m["objRot"]) for m in metas]), np.stack([np.ravel(m["objTrans"]) for m in metas]))
    mesh = mesh_dir / name / "textured_simple.obj" if mesh_dir else None
    return write_hoi_npz(out, fps, "y", {"right_joints": j}, {name: (poses, mesh)}, {"right": valid})


def from_oakink2(seq: Path, out: Path, mesh_dir: Path | None = None, fps: float = 120.0) -> Path:
    """OakInk2: ``anno_preview/{seq}.pkl`` with ``mocap_frame_id_list``, ``obj_list``, ``obj_transf``
    (object -> {frame id: (4, 4) object -> world [m]}), plus ``{seq}.verts.npz`` (right / left (T, 778, 3) [m], the
    posed MANO vertices you produced from its ``raw_mano`` with OakInk2's toolkit); meshes ``{obj}.obj`` in
    ``mesh_dir``. UNSURE: the key names, up axis (here ``"z"``), fps (120)."""
    with seq.with_suffix(".pkl").open("rb") as fh:
        anno = pickle.load(fh)  # the dataset's own format
    frames = list(anno["mocap_frame_id_list"])
    with np.load(seq.with_suffix(".verts.npz")) as z:
        hands = {f"{s}_mano_verts": z[s] for s in ("right", "left") if s in z.files}
    objects = {
        str(o): (np.stack([anno["obj_transf"][o][f] for f in frames]), mesh_dir / f"{o}.obj" if mesh_dir else None)
        for o in anno["obj_list"]
    }
    return write_hoi_npz(out, fps, "z", hands, objects)


def from_grab(seq: Path, out: Path, mesh_dir: Path | None = None, fps: float | None = None) -> Path:
    """GRAB: ``grab/{subject}/{seq}.npz`` (a pickled dict: ``framerate``, ``object`` {``params`` {``transl`` (T, 3),
    ``global_orient`` (T, 3)}, ``object_mesh``}) + ``{seq}.verts_rhand.npy`` (T, 778, 3) [m] from GRAB's
    ``save_grab_vertices``; meshes ``contact_meshes/{object}.ply``. UNSURE: up axis (here ``"z"``)."""
    data = np.load(seq, allow_pickle=True)  # the dataset's own format
    rate = float(data["framerate"]) if fps is None else fps
    obj = data["object"].item()
    name = Path(str(obj["object_mesh"])).stem
    poses = pose(obj["params"]["global_orient"], obj["params"]["transl"])
    verts = np.load(seq.with_suffix(".verts_rhand.npy"))
    mesh = mesh_dir / f"{name}.ply" if mesh_dir else None
    return write_hoi_npz(out, rate, "z", {"right_mano_verts": verts}, {name: (poses, mesh)})


def from_taco(seq: Path, out: Path, mesh_dir: Path | None = None, fps: float = 30.0) -> Path:
    """TACO: ``Object_Poses/{triplet}/{seq}/tool_{id}.npy`` / ``target_{id}.npy`` (T, 4, 4) object -> world [m],
    meshes ``object_models/{id}_cm.obj`` (centimetres: scaled to metres here), + ``{seq}/right_hand.verts.npy``
    (T, 778, 3) [m], the posed MANO vertices you produced from ``Hand_Poses`` with TACO's MANO code (the
    bundled take is such a file). UNSURE: the file names, fps (30, not stored), the mesh unit."""
    hands = {f"{s}_mano_verts": np.load(p) for s in ("right", "left") if (p := seq / f"{s}_hand.verts.npy").is_file()}
    objects = {}
    for f in sorted(seq.glob("*_*.npy")):
        if f.name.endswith("hand.verts.npy"):
            continue
        role, oid = f.stem.split("_", 1)
        mesh = None
        if mesh_dir:
            mesh = out.parent / f"{role}_{oid}.obj"
            out.parent.mkdir(parents=True, exist_ok=True)
            _write_scaled_obj(mesh_dir / f"{oid}_cm.obj", mesh, 0.01)
        objects[f"{role}_{oid}"] = (np.load(f), mesh)
    return write_hoi_npz(out, fps, "z", hands, objects)


def _write_scaled_obj(src: Path, dst: Path, scale: float) -> None:
    import trimesh

    mesh = trimesh.load(src, force="mesh")
    mesh.apply_scale(scale)
    mesh.export(dst)


CONVERTERS = {
    "arctic": from_arctic,
    "dexycb": from_dexycb,
    "ho3d": from_ho3d,
    "oakink2": from_oakink2,
    "grab": from_grab,
    "taco": from_taco,
}


def main(argv: list[str] | None = None) -> Path:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dataset", choices=sorted(CONVERTERS))
    parser.add_argument("input", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--mesh-dir", type=Path, default=None)
    args = parser.parse_args(argv)
    out = CONVERTERS[args.dataset](args.input, args.out, args.mesh_dir)
    print(f"wrote {out}")
    return out


if __name__ == "__main__":
    main()
