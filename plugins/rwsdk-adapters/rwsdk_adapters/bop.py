"""Reader for one BOP scene: ``scene_gt.json`` + ``scene_camera.json`` -> camera-frame object tracks.

Input: a BOP scene folder (e.g. ``test/000048``) or its ``scene_gt.json``. Frames are the image ids
found in ``scene_gt.json`` (sorted); timestamps are ``im_id / fps`` (BOP stores no times). Each
``obj_id`` becomes an :class:`ObjectTrack` named ``obj_{id:06d}``; a second instance of the same
object in a frame becomes ``obj_{id:06d}_1`` (BOP does not track instances, so identity beyond
the first is by order in the file: an assumption recorded in the provenance). Frames where an
object is not annotated are invalid (NaN poses). With ``models_dir`` the mesh path
``obj_{id:06d}.ply`` and ``scale = 0.001`` (BOP models are in mm) are set.

Camera: ``cam_K`` of the first frame (a warning when it varies); when every frame has
``cam_R_w2c`` / ``cam_t_w2c``, ``Camera.T_world_camera`` (T, 4, 4) is their inverse.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from rwsdk.conventions import invert_pose
from rwsdk.core.demo import Camera, HOIDemo
from rwsdk.core.object import ObjectTrack
from rwsdk.errors import FileFormatError
from rwsdk_adapters._bop_common import mesh_for, object_name, pose_mm
from rwsdk_adapters._common import check_fps, check_options, index_timestamps

OPTIONS = ("fps", "models_dir", "license")


def _scene_files(path: Path) -> tuple[Path, Path]:
    folder = path.parent if path.is_file() else path
    return folder / "scene_gt.json", folder / "scene_camera.json"


def _load_json(path: Path) -> dict:
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise FileFormatError(path, "missing (a BOP scene needs scene_gt.json and scene_camera.json)") from None
    except (OSError, ValueError) as exc:
        raise FileFormatError(path, f"not valid JSON: {exc}") from None
    if not isinstance(data, dict):
        raise FileFormatError(path, f"expected an object keyed by image id, got {type(data).__name__}")
    try:
        return {int(k): v for k, v in data.items()}
    except ValueError:
        raise FileFormatError(path, "keys must be integer image ids") from None


class BopSceneReader:
    """``rwsdk.readers`` plugin ``bop``: a BOP scene's ground-truth (or estimated) poses."""

    name = "bop"
    conformance: ClassVar[dict[str, Any]] = {
        "samples": [
            {"path": "samples/bop_scene/000001", "frames": 6, "valid_frames": {"object:obj_000001": 6, "object:obj_000002": 4}}
        ]
    }

    def sniff(self, path: Path) -> bool:
        path = Path(path)
        gt, cam = _scene_files(path)
        if path.is_file() and path.name != "scene_gt.json":
            return False
        return gt.is_file() and cam.is_file()

    def read(self, path: Path, **options: Any) -> HOIDemo:
        """Options: fps (30.0) for ``im_id / fps``; models_dir (BOP ``models`` folder); license."""
        check_options(self.name, options, OPTIONS)
        fps = check_fps(self.name, options.get("fps", 30.0))
        gt_path, cam_path = _scene_files(Path(path))
        gt, cams = _load_json(gt_path), _load_json(cam_path)
        if not gt:
            raise FileFormatError(gt_path, "no image ids")
        ids = np.array(sorted(gt))
        missing = [i for i in ids if i not in cams]
        if missing:
            raise FileFormatError(cam_path, f"no camera for image id {missing[0]} of scene_gt.json")
        T = len(ids)
        repairs: list[float] = []
        tracks: dict[tuple[int, int], np.ndarray] = {}
        for f, im in enumerate(ids):
            seen: dict[int, int] = {}
            if not isinstance(gt[im], list):
                raise FileFormatError(gt_path, f"image {im}: expected a list of annotations")
            for j, ann in enumerate(gt[im]):
                where = f"image {im} annotation {j}"
                try:
                    oid = int(ann["obj_id"])
                    pose = pose_mm(ann["cam_R_m2c"], ann["cam_t_m2c"], gt_path, where, repairs)
                except (KeyError, TypeError, ValueError) as exc:
                    raise FileFormatError(gt_path, f"{where}: needs obj_id, cam_R_m2c, cam_t_m2c ({exc})") from None
                k = seen.get(oid, 0)
                seen[oid] = k + 1
                tracks.setdefault((oid, k), np.full((T, 4, 4), np.nan))[f] = pose
        t, clock = index_timestamps(ids, fps, gt_path)
        models = options.get("models_dir")
        objects = tuple(
            ObjectTrack(
                name=object_name(oid, k),
                timestamps=t,
                poses=P,
                valid=~np.isnan(P[:, 0, 0]),
                mesh=mesh_for(models, oid),
                scale=0.001 if mesh_for(models, oid) else 1.0,
                uid=str(oid),
            )
            for (oid, k), P in sorted(tracks.items())
        )
        camera, cam_notes = _camera(cams, ids, cam_path)
        prov = {
            "dataset": f"BOP scene {gt_path.parent.name}",
            "license": options.get("license") or "unknown (pass license=...)",
            "quaternion_order_read": "none: rotation matrices (row-wise)",
            "frame_read": "OpenCV camera frame (BOP cam_R_m2c, cam_t_m2c)",
            "demo_frame": "'camera'",
            "conversions": [
                "cam_t_m2c mm -> m",
                f"timestamps im_id / fps with fps={fps:g}",
                clock,
                f"{len(repairs)} rotations projected onto SO(3) (deviation up to {max(repairs, default=0):.2g})",
            ]
            + cam_notes,
            "assumptions": ["a second instance of one obj_id in a frame is matched across frames by its order in the file"]
            if any(k for _, k in tracks)
            else [],
            "frames": T,
        }
        return HOIDemo(timestamps=t, objects=objects, camera=camera, frame="camera", provenance=prov)

    def describe(self) -> dict[str, str]:
        return {
            "format": "BOP scene folder: scene_gt.json (obj_id, cam_R_m2c row-wise, cam_t_m2c mm) + scene_camera.json",
            "quaternion_order": "none read (rotation matrices)",
            "frame": "camera (OpenCV); Camera.T_world_camera from cam_R_w2c / cam_t_w2c when every frame has them",
            "conversions": "mm -> m, timestamps im_id / fps, near-rotations projected onto SO(3) (<= 1e-3)",
            "options": "fps=30.0, models_dir=None, license=None",
        }


def _camera(cams: dict, ids: np.ndarray, path: Path) -> tuple[Camera, list[str]]:
    notes: list[str] = []
    try:
        Ks = np.array([np.asarray(cams[i]["cam_K"], dtype=float).reshape(3, 3) for i in ids])
    except (KeyError, TypeError, ValueError) as exc:
        raise FileFormatError(path, f"every image needs cam_K (9 numbers, row-wise): {exc}") from None
    if np.abs(Ks - Ks[0]).max() > 1e-6:
        warnings.warn(f"{path}: cam_K varies between images; the first image's K is kept", UserWarning, stacklevel=3)
        notes.append("cam_K varies between images: the first image's K kept")
    has = [("cam_R_w2c" in cams[i]) and ("cam_t_w2c" in cams[i]) for i in ids]
    if not any(has):
        return Camera(intrinsics=Ks[0]), notes
    if not all(has):
        raise FileFormatError(path, f"cam_R_w2c / cam_t_w2c given for image {ids[has.index(True)]} but not for all images")
    repairs: list[float] = []
    T_cw = np.array([pose_mm(cams[i]["cam_R_w2c"], cams[i]["cam_t_w2c"], path, f"image {i} cam_R_w2c", repairs) for i in ids])
    notes.append("Camera.T_world_camera = inverse of (cam_R_w2c, cam_t_w2c mm -> m)")
    return Camera(intrinsics=Ks[0], T_world_camera=invert_pose(T_cw)), notes
