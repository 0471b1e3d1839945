"""Load an embodiment's robot model file (URDF or MJCF) into a ``mujoco.MjSpec`` ready for a scene.

The model file is the one the embodiment's :class:`rwsdk.kinematics.RobotModel` was built from, so
the simulated kinematics are the embodiment's. The file's own actuators, sensors and keyframes are
removed (the scene adds position servos for exactly the trajectory's joints), every top-level body is
moved by the model's ``base_pose`` (the MuJoCo world frame is the canonical frame A), bodies get
gravity compensation (``gravcomp = 1``: position servos then track like a real controller with
feed-forward). Collision filtering is set by :func:`rwsdk_mujoco.scene.build_scene`.
"""

from __future__ import annotations

import re
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from rwsdk.conventions import matrix_to_quat_wxyz, quat_wxyz_to_matrix
from rwsdk.errors import FileFormatError


def _urdf_with_paths(path: Path, package_dirs: tuple[str, ...]) -> str:
    """URDF text with ``package://`` URIs made absolute and a MuJoCo compiler block that keeps fixed links."""
    text = path.read_text()

    def resolve(match: re.Match[str]) -> str:
        rel = match.group(1)
        for d in (*package_dirs, *map(str, path.parents)):
            if (Path(d) / rel).is_file():
                return f'filename="{(Path(d) / rel).resolve()}"'
        raise FileFormatError(path, f"mesh 'package://{rel}' not found under {list(package_dirs)} or the file's parents")

    # MuJoCo decodes STL / OBJ / MSH only: visual elements with other meshes (COLLADA) are dropped,
    # the collision meshes then render in their place
    text = re.sub(r"<visual>(?:(?!</visual>).)*?\.(?:dae|DAE)\"(?:(?!</visual>).)*</visual>", "", text, flags=re.S)
    text = re.sub(r'filename="package://([^"]+)"', resolve, text)
    text = re.sub(r'filename="(?!/)([^"]+)"', lambda m: f'filename="{(path.parent / m.group(1)).resolve()}"', text)
    block = '<mujoco><compiler discardvisual="false" fusestatic="false" strippath="false" balanceinertia="true"/></mujoco>'
    return re.sub(r"(<robot[^>]*>)", r"\1" + block, text, count=1)


def load_robot_spec(model: Any) -> Any:
    """``mujoco.MjSpec`` of ``model`` (a :class:`rwsdk.kinematics.RobotModel`), placed at its base pose.

    Raises:
        FileFormatError: MuJoCo cannot parse or compile the model file.
    """
    import mujoco

    path = Path(model.source_path)
    try:
        if model.source_format == "urdf":
            with tempfile.TemporaryDirectory() as tmp:
                urdf = Path(tmp) / path.name
                urdf.write_text(_urdf_with_paths(path, tuple(model.package_dirs)))
                spec = mujoco.MjSpec.from_file(str(urdf))
                spec.compile()  # meshes are read now, while the temporary file still exists
        else:
            spec = mujoco.MjSpec.from_file(str(path))
    except (ValueError, mujoco.FatalError) as exc:
        raise FileFormatError(path, f"MuJoCo cannot load the robot model: {exc}") from None
    for kind in ("actuators", "sensors", "keys", "tendons", "equalities"):
        for el in list(getattr(spec, kind)):
            spec.delete(el)
    base = np.asarray(model.base_pose, float)
    for body in spec.worldbody.bodies:
        quat = np.asarray(body.quat, float)
        local = pose_of(body.pos, quat / np.linalg.norm(quat))
        placed = base @ local
        body.pos, body.quat = placed[:3, 3], matrix_to_quat_wxyz(placed[:3, :3])
    for body in spec.bodies:
        body.gravcomp = 1.0
    for joint in spec.joints:
        joint.armature = max(float(joint.armature), 0.05)
        damping = np.array(joint.damping, float)  # (3,) in MuJoCo 4: linear coefficient first
        damping[0] = max(damping[0], 1.0)
        joint.damping = damping
        joint.frictionloss = 0.0
    return spec


def pose_of(pos: Any, quat: Any) -> np.ndarray:
    """(4, 4) pose from MuJoCo position (3,) and (w, x, y, z) quaternion (4,)."""
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = quat_wxyz_to_matrix(np.asarray(quat, float)), np.asarray(pos, float)
    return T
