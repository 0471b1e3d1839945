"""Reader for BOP19 pose-estimation results (``.csv``), the format MegaPose, FoundationPose and
other BOP challenge entries write.

Format (BOP challenge, "format of results"): a header line ``scene_id,im_id,obj_id,score,R,t,time``
then one estimate per line; ``R`` is 9 numbers (row-wise, space-separated), ``t`` 3 numbers [mm],
both model -> OpenCV camera; ``time`` [s] per image (-1 when unknown). One file may hold several
scenes: pick one with ``scene_id`` (required when there are several).

Per (image, object) the estimate with the highest score is kept (BOP allows several hypotheses);
the number dropped is in the provenance. Frames are the image ids that have at least one estimate,
timestamps ``im_id / fps``; an object without an estimate in a frame is invalid there.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from rwsdk.core.demo import HOIDemo
from rwsdk.core.object import ObjectTrack
from rwsdk.errors import FileFormatError, ValidationError
from rwsdk_adapters._bop_common import mesh_for, object_name, pose_mm
from rwsdk_adapters._common import check_fps, check_options, index_timestamps, numbers_in

HEADER = ("scene_id", "im_id", "obj_id", "score", "R", "t", "time")
OPTIONS = ("scene_id", "fps", "models_dir", "min_score", "license")


def _header(line: str) -> tuple[str, ...]:
    return tuple(p.strip() for p in line.strip().split(","))


class BopResultsReader:
    """``rwsdk.readers`` plugin ``bop_results``: a BOP19 results CSV -> camera-frame object tracks."""

    name = "bop_results"
    conformance: ClassVar[dict[str, Any]] = {
        "samples": [
            {"path": "samples/bop_results.csv", "frames": 6, "valid_frames": {"object:obj_000001": 6, "object:obj_000002": 4}}
        ]
    }

    def sniff(self, path: Path) -> bool:
        path = Path(path)
        if not path.is_file() or path.suffix.lower() != ".csv":
            return False
        try:
            with path.open(encoding="utf-8", errors="replace") as fh:
                return _header(fh.readline()) == HEADER
        except OSError:
            return False

    def read(self, path: Path, **options: Any) -> HOIDemo:
        """Options: scene_id, fps (30.0), models_dir, min_score (keep estimates scoring at least this), license."""
        check_options(self.name, options, OPTIONS)
        fps = check_fps(self.name, options.get("fps", 30.0))
        path = Path(path)
        try:
            lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
        except OSError as exc:
            raise FileFormatError(path, f"cannot read: {exc}") from None
        if not lines or _header(lines[0]) != HEADER:
            raise FileFormatError(path, f"line 1: expected the header {','.join(HEADER)}")
        rows = []
        for n, line in enumerate(lines[1:], start=2):
            if not line.strip():
                continue
            parts = line.split(",")
            if len(parts) != 7:
                raise FileFormatError(path, f"line {n}: expected 7 comma-separated fields, got {len(parts)}")
            head = numbers_in(" ".join(parts[:4]), path, n, 4, "scene_id im_id obj_id score")
            R = numbers_in(parts[4], path, n, 9, "R row-wise")
            t = numbers_in(parts[5], path, n, 3, "t [mm]")
            if not (np.isfinite(head).all() and all(float(h).is_integer() for h in head[:3])):
                raise FileFormatError(path, f"line {n}: scene_id, im_id, obj_id must be integers and score finite")
            rows.append((n, int(head[0]), int(head[1]), int(head[2]), head[3], R, t))
        if not rows:
            raise FileFormatError(path, "no estimates after the header")
        scenes = sorted({r[1] for r in rows})
        scene = options.get("scene_id")
        if scene is None and len(scenes) > 1:
            raise ValidationError("bop_results reader option scene_id", f"one of {scenes} (the file holds several)", "None")
        scene = scenes[0] if scene is None else int(scene)
        if scene not in scenes:
            raise ValidationError("bop_results reader option scene_id", f"one of {scenes}", repr(scene))
        min_score = options.get("min_score")
        rows = [r for r in rows if r[1] == scene and (min_score is None or r[4] >= float(min_score))]
        if not rows:
            raise FileFormatError(path, f"no estimate of scene {scene} scores at least {min_score}")
        best: dict[tuple[int, int], tuple] = {}
        for r in rows:
            key = (r[2], r[3])
            if key not in best or r[4] > best[key][4]:
                best[key] = r
        ids = np.array(sorted({k[0] for k in best}))
        index = {im: i for i, im in enumerate(ids)}
        t, clock = index_timestamps(ids, fps, path)
        repairs: list[float] = []
        poses: dict[int, np.ndarray] = {}
        for (im, oid), r in best.items():
            P = poses.setdefault(oid, np.full((len(ids), 4, 4), np.nan))
            P[index[im]] = pose_mm(r[5], r[6], path, f"line {r[0]}", repairs)
        models = options.get("models_dir")
        objects = tuple(
            ObjectTrack(
                name=object_name(oid),
                timestamps=t,
                poses=P,
                valid=~np.isnan(P[:, 0, 0]),
                mesh=mesh_for(models, oid),
                scale=0.001 if mesh_for(models, oid) else 1.0,
                uid=str(oid),
            )
            for oid, P in sorted(poses.items())
        )
        prov = {
            "dataset": f"BOP results {path.name}, scene {scene}",
            "license": options.get("license") or "unknown (pass license=...)",
            "quaternion_order_read": "none: rotation matrices (row-wise)",
            "frame_read": "OpenCV camera frame (BOP R, t model -> camera)",
            "demo_frame": "'camera' (no intrinsics in a results file)",
            "conversions": [
                "t mm -> m",
                f"timestamps im_id / fps with fps={fps:g}",
                clock,
                f"highest-scoring estimate per (image, object) kept; {len(rows) - len(best)} others dropped",
                f"{len(repairs)} rotations projected onto SO(3) (deviation up to {max(repairs, default=0):.2g})",
            ],
            "frames": len(ids),
        }
        return HOIDemo(timestamps=t, objects=objects, frame="camera", provenance=prov)

    def describe(self) -> dict[str, str]:
        return {
            "format": "BOP19 results CSV: scene_id,im_id,obj_id,score,R,t,time (R row-wise, t mm)",
            "quaternion_order": "none read (rotation matrices)",
            "frame": "camera (OpenCV)",
            "conversions": "mm -> m, best score per (image, object), timestamps im_id / fps",
            "options": "scene_id (when several), fps=30.0, models_dir=None, min_score=None, license=None",
        }
