"""Reader for TUM-format camera trajectories (DROID-SLAM, ORB-SLAM, evo): ``t tx ty tz qx qy qz qw``.

Format (TUM RGB-D benchmark): one pose per line, ``timestamp tx ty tz qx qy qz qw``, timestamp [s],
translation [m], unit quaternion *scalar-last*, the camera's pose in the world (camera -> world);
``#`` starts a comment. DROID-SLAM's ``droid.terminate()`` returns exactly this per frame (camera
to world, t then q xyzw) and is usually saved in this format with its timestamps.

Converted: quaternions xyzw -> wxyz (norms within 1e-3 of 1 are renormalised, beyond is an error),
timestamps kept (the clock policy :func:`rwsdk.core.clock.check_clock` refuses duplicate, backwards and
strongly irregular ones, naming the lines) and shifted so the first is 0 (the original start is in the
provenance). The world is the SLAM system's (for DROID-SLAM: the first camera's frame, arbitrary scale when
monocular); ``scale`` multiplies translations.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from rwsdk.conventions import pose_from_quat_wxyz, quat_xyzw_to_wxyz
from rwsdk.core.clock import check_clock
from rwsdk.core.demo import Camera, HOIDemo
from rwsdk.errors import FileFormatError
from rwsdk_adapters._common import check_options, check_positive, numbers_in

OPTIONS = ("scale", "license")
SUFFIXES = (".txt", ".tum")


class TumTrajectoryReader:
    """``rwsdk.readers`` plugin ``tum_trajectory``: a TUM trajectory -> demo holding the camera poses."""

    name = "tum_trajectory"
    conformance: ClassVar[dict[str, Any]] = {"samples": [{"path": "samples/tum_trajectory.txt", "frames": 8}]}

    def sniff(self, path: Path) -> bool:
        path = Path(path)
        if not path.is_file() or path.suffix.lower() not in SUFFIXES:
            return False
        try:
            with path.open(encoding="utf-8", errors="replace") as fh:
                rows = [ln for ln in (fh.readline() for _ in range(20)) if ln.strip() and not ln.lstrip().startswith("#")]
            if not rows:
                return False
            for ln in rows[:5]:
                parts = ln.split()
                if len(parts) != 8:
                    return False
                [float(p) for p in parts]
        except (OSError, ValueError):
            return False
        return True

    def read(self, path: Path, **options: Any) -> HOIDemo:
        """Options: scale (1.0, multiplies translations), license."""
        check_options(self.name, options, OPTIONS)
        scale = check_positive("tum_trajectory reader option scale", options.get("scale", 1.0))
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8", errors="replace")
        except OSError as exc:
            raise FileFormatError(path, f"cannot read: {exc}") from None
        rows, linenos = [], []
        for n, line in enumerate(text.splitlines(), start=1):
            if line.strip() and not line.lstrip().startswith("#"):
                rows.append(numbers_in(line, path, n, 8, "timestamp tx ty tz qx qy qz qw"))
                linenos.append(n)
        if not rows:
            raise FileFormatError(path, "no poses")
        a = np.array(rows)
        bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
        if bad.size:
            raise FileFormatError(path, f"line {linenos[bad[0]]}: not finite")
        clock = check_clock(
            path, a[:, 0], label=lambda i: f"line {linenos[i]}",
            hint="TUM timestamps are seconds, one pose per capture time",
        )  # fmt: skip
        norms = np.linalg.norm(a[:, 4:8], axis=1)
        off = np.flatnonzero(np.abs(norms - 1.0) > 1e-3)
        if off.size:
            raise FileFormatError(path, f"line {linenos[off[0]]}: quaternion norm {norms[off[0]]:.6g}, expected 1")
        q = quat_xyzw_to_wxyz(a[:, 4:8] / norms[:, None])
        T_wc = pose_from_quat_wxyz(a[:, 1:4] * scale, q)
        t = a[:, 0] - a[0, 0]
        prov = {
            "dataset": f"TUM trajectory {path.name}",
            "license": options.get("license") or "unknown (pass license=...)",
            "quaternion_order_read": "xyzw (TUM: qx qy qz qw), converted to wxyz",
            "frame_read": "the SLAM world frame (camera -> world poses); not necessarily z-up",
            "demo_frame": "'world' = the trajectory's world; the demo holds only the camera",
            "conversions": [
                "quaternions xyzw -> wxyz" + (" and renormalised" if np.abs(norms - 1).max() > 1e-9 else ""),
                f"timestamps shifted by -{float(a[0, 0])!r} s (first frame at 0)",
                clock,
                f"translations x {scale:g}",
            ],
            "frames": len(a),
            "start_timestamp": float(a[0, 0]),
        }
        return HOIDemo(timestamps=t, camera=Camera(T_world_camera=T_wc), frame="world", provenance=prov)

    def describe(self) -> dict[str, str]:
        return {
            "format": "TUM trajectory text: timestamp tx ty tz qx qy qz qw per line (camera -> world)",
            "quaternion_order": "xyzw read, converted to wxyz",
            "frame": "world = the trajectory's; camera-only demo",
            "conversions": "xyzw -> wxyz, timestamps shifted to start at 0",
            "options": "scale=1.0, license=None",
        }
