"""BOP conventions shared by the scene and results readers.

BOP (https://bop.felk.cvut.cz, bop_toolkit ``docs/bop_datasets_format.md``): poses
``cam_R_m2c`` (3x3 row-wise) and ``cam_t_m2c`` [mm] map model points to the OpenCV camera frame
(x right, y down, z forward); models ``models/obj_{obj_id:06d}.ply`` are in millimetres; the
optional ``cam_R_w2c`` / ``cam_t_w2c`` [mm] of ``scene_camera.json`` map world to camera.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import make_pose
from rwsdk_adapters._common import proper_rotation

MM = 1e-3


def object_name(obj_id: int, instance: int = 0) -> str:
    """``obj_000005`` for the first instance of object 5 in a frame, ``obj_000005_1`` for the second."""
    return f"obj_{obj_id:06d}" + (f"_{instance}" if instance else "")


def pose_mm(R_rowwise: object, t_mm: object, path: Path, where: str, repairs: list[float]) -> NDArray[np.float64]:
    """A BOP (R row-wise, t [mm]) pair -> (4, 4) pose [m]; rotations repaired within tolerance are counted."""
    R = np.asarray(R_rowwise, dtype=float)
    t = np.asarray(t_mm, dtype=float)
    if R.size != 9 or t.size != 3:
        from rwsdk.errors import FileFormatError

        raise FileFormatError(path, f"{where}: expected 9 rotation and 3 translation numbers, got {R.size} and {t.size}")
    R, dev = proper_rotation(R.reshape(3, 3), path, where)
    if dev > 1e-6:
        repairs.append(dev)
    return make_pose(R, t.reshape(3) * MM)


def mesh_for(models_dir: Path | None, obj_id: int) -> str | None:
    """``models_dir/obj_{id:06d}.ply`` when it exists."""
    if models_dir is None:
        return None
    p = Path(models_dir) / f"obj_{obj_id:06d}.ply"
    return str(p) if p.is_file() else None
