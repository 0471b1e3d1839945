"""Reader for FoundationPose tracking output: ``ob_in_cam/<frame id>.txt`` -> one object track.

FoundationPose's demo writes, per frame, the 4x4 object-to-camera pose [m] (OpenCV camera frame)
as ``np.savetxt`` text to ``<debug_dir>/ob_in_cam/<id>.txt`` where ``<id>`` is the RGB image's
file stem. Input: that ``ob_in_cam`` folder or its parent. Frame order: stems sorted numerically
when all are integers, else by name.

Timestamps: ``stem_unit="index"`` (default) gives ``i / fps`` for the i-th file;
``stem_unit="ns"`` reads the stems as nanosecond timestamps (FoundationPose's demo data names
frames by capture time in ns) and subtracts the first. ``cam_K``: a ``cam_K.txt`` (3x3, the
demo's intrinsics file) to record the intrinsics; looked for beside ``ob_in_cam`` when not given.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from rwsdk.conventions import make_pose
from rwsdk.core.clock import check_clock
from rwsdk.core.demo import Camera, HOIDemo
from rwsdk.core.object import ObjectTrack
from rwsdk.errors import FileFormatError, ValidationError
from rwsdk_adapters._common import check_fps, check_options, numbers_in, proper_rotation

OPTIONS = ("fps", "stem_unit", "name", "mesh", "cam_K", "license")


def _pose_dir(path: Path) -> Path:
    return path if path.name == "ob_in_cam" else path / "ob_in_cam"


def _read_matrix(path: Path, rows: int) -> np.ndarray:
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
        lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    except OSError as exc:
        raise FileFormatError(path, f"cannot read: {exc}") from None
    if len(lines) != rows:
        raise FileFormatError(path, f"expected {rows} rows of {rows} numbers, got {len(lines)} rows")
    return np.array([numbers_in(ln, path, i + 1, rows, f"matrix row {i + 1}") for i, ln in enumerate(lines)])


class FoundationPoseReader:
    """``rwsdk.readers`` plugin ``foundationpose``: FoundationPose ``ob_in_cam`` poses -> camera-frame track."""

    name = "foundationpose"
    conformance: ClassVar[dict[str, Any]] = {
        "samples": [{"path": "samples/foundationpose", "frames": 5, "valid_frames": {"object:object": 5}}]
    }

    def sniff(self, path: Path) -> bool:
        path = Path(path)
        d = _pose_dir(path)
        return path.is_dir() and d.is_dir() and any(d.glob("*.txt"))

    def read(self, path: Path, **options: Any) -> HOIDemo:
        """Options: fps (30.0), stem_unit ("index" | "ns"), name ("object"), mesh (path [m]), cam_K, license."""
        check_options(self.name, options, OPTIONS)
        d = _pose_dir(Path(path))
        files = list(d.glob("*.txt"))
        if not files:
            raise FileFormatError(d, "no <frame id>.txt pose files")
        numeric = all(f.stem.isdigit() for f in files)
        files.sort(key=(lambda f: int(f.stem)) if numeric else (lambda f: f.name))
        unit = options.get("stem_unit", "index")
        if unit == "ns":
            if not numeric:
                bad = next(f.name for f in files if not f.stem.isdigit())
                raise FileFormatError(d / bad, "stem_unit='ns' needs integer file stems (nanoseconds)")
            ns = np.array([int(f.stem) for f in files], dtype=np.int64)
            t = (ns - ns[0]).astype(float) * 1e-9
            timing = "timestamps from the file stems [ns], first frame at 0; " + check_clock(
                d, t, label=lambda i: files[i].name, hint="stem_unit='ns' reads the stems as nanoseconds"
            )
        elif unit == "index":
            fps = check_fps(self.name, options.get("fps", 30.0))
            t = np.arange(len(files)) / fps
            timing = f"timestamps i / fps with fps={fps:g} (files in stem order); " + check_clock(d, t)
        else:
            raise ValidationError("foundationpose reader option stem_unit", "'index' or 'ns'", repr(unit))
        poses = np.empty((len(files), 4, 4))
        repaired = 0
        for i, f in enumerate(files):
            M = _read_matrix(f, 4)
            if np.abs(M[3] - [0, 0, 0, 1]).max() > 1e-9:
                raise FileFormatError(f, f"last row must be 0 0 0 1, got {M[3].tolist()}")
            R, dev = proper_rotation(M[:3, :3], f, "rotation")
            repaired += dev > 1e-6
            poses[i] = make_pose(R, M[:3, 3])
        camera = None
        k_path = Path(options["cam_K"]) if options.get("cam_K") else d.parent / "cam_K.txt"
        if options.get("cam_K") or k_path.is_file():
            camera = Camera(intrinsics=_read_matrix(k_path, 3))
        name = options.get("name", "object")
        obj = ObjectTrack(name=name, timestamps=t, poses=poses, mesh=options.get("mesh"))
        prov = {
            "dataset": f"FoundationPose output {d}",
            "license": options.get("license") or "unknown (pass license=...)",
            "quaternion_order_read": "none: 4x4 matrices",
            "frame_read": "object-to-camera poses [m], OpenCV camera frame",
            "demo_frame": "'camera'",
            "conversions": [timing, f"{repaired} rotations projected onto SO(3)"]
            + ([f"intrinsics from {k_path}"] if camera is not None else []),
            "frames": len(files),
        }
        return HOIDemo(timestamps=t, objects=(obj,), camera=camera, frame="camera", provenance=prov)

    def describe(self) -> dict[str, str]:
        return {
            "format": "FoundationPose ob_in_cam/<id>.txt: 4x4 object-to-camera pose per frame [m] (np.savetxt)",
            "quaternion_order": "none read (4x4 matrices)",
            "frame": "camera (OpenCV)",
            "conversions": "timestamps i / fps or stems as ns; near-rotations projected onto SO(3)",
            "options": "fps=30.0, stem_unit='index', name='object', mesh=None, cam_K=None (cam_K.txt beside), license=None",
        }
