"""Reader for a COLMAP text model (``cameras.txt`` + ``images.txt``) -> a camera trajectory.

COLMAP's documented text format: ``cameras.txt`` lines ``CAMERA_ID MODEL WIDTH HEIGHT PARAMS...``;
``images.txt`` two lines per image, ``IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME`` then the
image's 2D points (possibly an empty line). (QW, QX, QY, QZ) is scalar-first like rwsdk's, and
(R(q), t) maps world points into the camera (OpenCV axes): ``Camera.T_world_camera`` is its inverse.

Input: the model folder, or a folder holding ``sparse/0`` or ``sparse``. Frames are the images
sorted by NAME (COLMAP's own order is registration order); timestamps ``i / fps``. The demo has
no hands or objects: it carries the camera, to lift camera-frame tracks of the same video
(:func:`rwsdk_adapters.camera.with_camera_trajectory`). The world is COLMAP's: arbitrary
orientation (not z-up) and, from images alone, arbitrary scale; ``scale`` multiplies translations.
Distortion parameters are not kept (``Camera`` is a pinhole): the provenance lists them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from rwsdk.conventions import invert_pose, pose_from_quat_wxyz
from rwsdk.core.clock import check_clock
from rwsdk.core.demo import Camera, HOIDemo
from rwsdk.errors import FileFormatError
from rwsdk_adapters._common import check_fps, check_options, check_positive, numbers_in

OPTIONS = ("fps", "scale", "license")
SINGLE_FOCAL = {"SIMPLE_PINHOLE", "SIMPLE_RADIAL", "RADIAL", "SIMPLE_RADIAL_FISHEYE", "RADIAL_FISHEYE"}
MODELS = SINGLE_FOCAL | {"PINHOLE", "OPENCV", "OPENCV_FISHEYE", "FULL_OPENCV", "FOV", "THIN_PRISM_FISHEYE"}


def model_dir(path: Path) -> Path | None:
    """The folder holding cameras.txt and images.txt, or None."""
    for d in (path, path / "sparse" / "0", path / "sparse"):
        if (d / "cameras.txt").is_file() and (d / "images.txt").is_file():
            return d
    return None


def _data_lines(path: Path) -> list[tuple[int, str]]:
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise FileFormatError(path, f"cannot read: {exc}") from None
    return [(n, ln) for n, ln in enumerate(text.splitlines(), start=1) if not ln.lstrip().startswith("#")]


def read_cameras(path: Path) -> dict[int, tuple[str, int, int, np.ndarray, np.ndarray]]:
    """camera id -> (model, width, height, K (3, 3), extra params)."""
    cams = {}
    for n, line in _data_lines(path):
        parts = line.split()
        if not parts:
            continue
        if len(parts) < 5 or parts[1] not in MODELS:
            raise FileFormatError(
                path, f"line {n}: expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS with a COLMAP model, got {line[:80]!r}"
            )
        p = numbers_in(" ".join(parts[4:]), path, n, None, "camera params")
        if parts[1] in SINGLE_FOCAL:
            fx = fy = p[0]
            cx, cy, extra = p[1], p[2], p[3:]
        else:
            fx, fy, cx, cy, extra = p[0], p[1], p[2], p[3], p[4:]
        K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
        if not (parts[0].isdigit() and parts[2].isdigit() and parts[3].isdigit()):
            raise FileFormatError(path, f"line {n}: CAMERA_ID, WIDTH and HEIGHT must be integers, got {line[:80]!r}")
        cams[int(parts[0])] = (parts[1], int(parts[2]), int(parts[3]), K, np.asarray(extra))
    return cams


def read_images(path: Path) -> list[tuple[str, np.ndarray, int]]:
    """(name, T_camera_world (4, 4) [model units], camera id) per image, in file order."""
    lines = _data_lines(path)
    out = []
    i = 0
    while i < len(lines):
        n, line = lines[i]
        if not line.strip():
            i += 1
            continue
        parts = line.split()
        if len(parts) < 10:
            raise FileFormatError(path, f"line {n}: expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME, got {line[:80]!r}")
        v = numbers_in(" ".join(parts[1:9]), path, n, 8, "QW QX QY QZ TX TY TZ CAMERA_ID")
        if not (np.isfinite(v).all() and float(v[7]).is_integer()):
            raise FileFormatError(path, f"line {n}: non-finite pose or non-integer CAMERA_ID: {line[:80]!r}")
        q = np.array(v[:4])
        norm = float(np.linalg.norm(q))
        if not 0.999 < norm < 1.001:
            raise FileFormatError(path, f"line {n}: quaternion (QW, QX, QY, QZ) has norm {norm:.6g}, expected 1")
        out.append((" ".join(parts[9:]), pose_from_quat_wxyz(v[4:7], q / norm), int(v[7])))
        i += 2  # the POINTS2D line follows every image line, even when empty
    return out


class ColmapReader:
    """``rwsdk.readers`` plugin ``colmap``: COLMAP text model -> demo holding the camera trajectory."""

    name = "colmap"
    conformance: ClassVar[dict[str, Any]] = {"samples": [{"path": "samples/colmap", "frames": 5}]}

    def sniff(self, path: Path) -> bool:
        path = Path(path)
        return path.is_dir() and model_dir(path) is not None

    def read(self, path: Path, **options: Any) -> HOIDemo:
        """Options: fps (30.0), scale (1.0, multiplies translations), license."""
        check_options(self.name, options, OPTIONS)
        fps = check_fps(self.name, options.get("fps", 30.0))
        scale = check_positive("colmap reader option scale", options.get("scale", 1.0))
        d = model_dir(Path(path))
        if d is None:
            raise FileFormatError(path, "no cameras.txt + images.txt here or in sparse/0 (export the model as text)")
        cams = read_cameras(d / "cameras.txt")
        images = sorted(read_images(d / "images.txt"), key=lambda im: im[0])
        if not images:
            raise FileFormatError(d / "images.txt", "no registered images")
        used = sorted({c for _, _, c in images})
        for c in used:
            if c not in cams:
                raise FileFormatError(d / "images.txt", f"camera id {c} is not in cameras.txt")
        model, w, h, K, extra = cams[images[0][2]]
        notes = []
        if len(used) > 1 and any(np.abs(cams[c][3] - K).max() > 1e-9 for c in used):
            notes.append(f"{len(used)} cameras with different intrinsics: the first image's camera kept")
        if extra.size and np.abs(extra).max() > 0:
            notes.append(f"{model} distortion parameters {extra.tolist()} not kept (pinhole Camera)")
        T_cw = np.array([T for _, T, _ in images])
        T_cw[:, :3, 3] *= scale
        t = np.arange(len(images)) / fps
        prov = {
            "dataset": f"COLMAP model {d}",
            "license": options.get("license") or "unknown (pass license=...)",
            "quaternion_order_read": "wxyz (COLMAP QW QX QY QZ, as rwsdk)",
            "frame_read": "COLMAP world (arbitrary orientation, not z-up; arbitrary scale without metric input)",
            "demo_frame": "'world' = COLMAP's world; the demo holds only the camera",
            "conversions": [
                "T_world_camera = inverse of COLMAP's world-to-camera (R(q), t)",
                f"images sorted by name; timestamps i / fps with fps={fps:g}",
                check_clock(d / "images.txt", t),
                f"translations x {scale:g}",
            ]
            + notes,
            "frames": len(images),
            "image_names": [n for n, _, _ in images],
        }
        camera = Camera(intrinsics=K, T_world_camera=invert_pose(T_cw), width=w, height=h)
        return HOIDemo(timestamps=t, camera=camera, frame="world", provenance=prov)

    def describe(self) -> dict[str, str]:
        return {
            "format": "COLMAP text model: cameras.txt + images.txt (in the folder, sparse/0 or sparse)",
            "quaternion_order": "wxyz (QW QX QY QZ)",
            "frame": "world = COLMAP's (not z-up); camera-only demo",
            "conversions": "world-to-camera inverted; images sorted by name; timestamps i / fps; distortion dropped",
            "options": "fps=30.0, scale=1.0, license=None",
        }
