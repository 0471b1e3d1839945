"""Writers of small files in the adapters' formats, following each format's published spec
(used to test the readers on known poses). Imported by name; not a conftest."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation


def random_poses(rng: np.random.Generator, n: int, t_scale: float = 1.0) -> np.ndarray:
    """(n, 4, 4) proper rigid poses with translations in [-t_scale, t_scale]."""
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = Rotation.random(n, random_state=rng).as_matrix()
    T[:, :3, 3] = rng.uniform(-t_scale, t_scale, (n, 3))
    return T


def write_bop_scene(
    folder: Path, ids, objects: dict[int, np.ndarray], K: np.ndarray, T_cw: np.ndarray | None = None, digits=None
):
    """scene_gt.json / scene_camera.json; ``objects`` maps obj_id -> (len(ids), 4, 4) poses [m], NaN = absent."""
    folder.mkdir(parents=True, exist_ok=True)
    r = (lambda v: [round(float(x), digits) for x in v]) if digits else (lambda v: [float(x) for x in v])
    gt, cam = {}, {}
    for f, im in enumerate(ids):
        anns = []
        for oid, P in objects.items():
            if np.isnan(P[f]).any():
                continue
            anns.append({"cam_R_m2c": r(P[f, :3, :3].ravel()), "cam_t_m2c": r(1000 * P[f, :3, 3]), "obj_id": oid})
        gt[str(im)] = anns
        cam[str(im)] = {"cam_K": r(K.ravel()), "depth_scale": 1.0}
        if T_cw is not None:
            cam[str(im)] |= {"cam_R_w2c": r(T_cw[f, :3, :3].ravel()), "cam_t_w2c": r(1000 * T_cw[f, :3, 3])}
    (folder / "scene_gt.json").write_text(json.dumps(gt, indent=2))
    (folder / "scene_camera.json").write_text(json.dumps(cam, indent=2))


def bop_results_line(scene: int, im: int, oid: int, score: float, T: np.ndarray, time: float = -1.0) -> str:
    R = " ".join(repr(float(x)) for x in T[:3, :3].ravel())
    t = " ".join(repr(float(x)) for x in 1000 * T[:3, 3])
    return f"{scene},{im},{oid},{score},{R},{t},{time}"


def write_colmap_text(folder: Path, names, T_cw: np.ndarray, camera_line: str, empty_points_for=()) -> None:
    """cameras.txt (one camera, id 1) and images.txt with COLMAP's header comments."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "cameras.txt").write_text(
        "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
        f"# Number of cameras: 1\n1 {camera_line}\n"
    )
    lines = ["# Image list with two lines of data per image:", "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME"]
    for i, (name, T) in enumerate(zip(names, T_cw), start=1):
        q = Rotation.from_matrix(T[:3, :3]).as_quat(scalar_first=True)
        lines.append(f"{i} " + " ".join(repr(float(x)) for x in (*q, *T[:3, 3])) + f" 1 {name}")
        lines.append("" if name in empty_points_for else "100.5 200.25 7 300.0 40.0 -1")
    (folder / "images.txt").write_text("\n".join(lines) + "\n")


def write_tum(path: Path, stamps, T_wc: np.ndarray, header: bool = True) -> None:
    rows = ["# timestamp tx ty tz qx qy qz qw"] if header else []
    for s, T in zip(stamps, T_wc):
        q = Rotation.from_matrix(T[:3, :3]).as_quat()  # scipy default: scalar-last (x, y, z, w)
        rows.append(" ".join(repr(float(x)) for x in (s, *T[:3, 3], *q)))
    path.write_text("\n".join(rows) + "\n")
