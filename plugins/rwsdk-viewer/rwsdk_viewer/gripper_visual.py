"""A gripper the simulator composes onto an arm (``gripper.in_model = false``: UR5e's Robotiq 2F-85, xArm7's
gripper), drawn on the arm's flange as the MuJoCo scene attaches it.

The gripper's MJCF is attached to a bare body by :func:`rwsdk_mujoco.attach_gripper` (the function the
simulator's scene uses, so the mount, joint names and file clean-up are the same), compiled by MuJoCo, and its
visual geoms (group 1, robosuite's convention) are posed by MuJoCo's own forward kinematics at the trajectory's
finger values: the driven joints from their trajectory columns, the mimic joints by their rule
``q = multiplier * q_driver + offset`` (a kinematic pose: the linkage's equality constraints are what the rule states).
"""

from __future__ import annotations

import logging
import warnings
from typing import Any

import numpy as np

from rwsdk.errors import ValidationError
from rwsdk_viewer.robot_visual import VisualPart

LOG = logging.getLogger("rwsdk_viewer")
MOUNT = "rwsdk_viewer_flange"
VISUAL_GROUP = 1


def _primitive(kind: int, size: np.ndarray) -> Any:
    import mujoco
    import trimesh

    t = mujoco.mjtGeom
    if kind == t.mjGEOM_BOX:
        return trimesh.creation.box(extents=2.0 * size[:3])
    if kind == t.mjGEOM_SPHERE:
        return trimesh.creation.icosphere(subdivisions=2, radius=float(size[0]))
    if kind == t.mjGEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=float(size[0]), height=2.0 * float(size[1]), sections=24)
    if kind == t.mjGEOM_CAPSULE:
        return trimesh.creation.capsule(radius=float(size[0]), height=2.0 * float(size[1]), count=[16, 16])
    return None


class GripperVisual:
    """The visual geoms of ``gripper`` (a GripperSpec with a MJCF source) posed at each trajectory frame.

    Args:
        gripper: the arm's :class:`rwsdk.embodiments.arm.gripper.GripperSpec`.
        columns: driven joint name -> (T,) values [rad or m] (the trajectory's gripper columns).
    """

    def __init__(self, gripper: Any, columns: dict[str, np.ndarray]) -> None:
        import mujoco
        from rwsdk_mujoco import attach_gripper

        missing = [j for j in gripper.joints if j not in columns]
        if missing:
            raise ValidationError(
                f"{gripper.name} gripper columns", f"the driven joints {list(gripper.joints)}", f"{missing} missing"
            )
        spec = mujoco.MjSpec()
        spec.worldbody.add_body(name=MOUNT)
        with warnings.catch_warnings(record=True) as caught:  # robosuite files: attach conflicts MuJoCo warns about
            warnings.simplefilter("always")
            attach_gripper(spec, MOUNT, gripper)
            model = spec.compile()
        for w in caught:
            LOG.info("%s gripper: %s", gripper.name, w.message)
        self.name, self.joints = gripper.name, tuple(gripper.joints)
        self._mj, self._model, self._data = mujoco, model, mujoco.MjData(model)
        self.num_frames = len(next(iter(columns.values()))) if columns else 0
        qpos: list[tuple[int, np.ndarray]] = []
        for name in gripper.joints:
            qpos.append((int(model.joint(name).qposadr[0]), np.asarray(columns[name], float)))
        driver = dict(zip(gripper.joints, (v for _, v in qpos)))
        for m in gripper.mimic:
            if m.driver in driver:
                qpos.append((int(model.joint(m.joint).qposadr[0]), m.multiplier * driver[m.driver] + m.offset))
        self._qpos = qpos
        self._geoms = [g for g in range(model.ngeom) if int(model.geom_group[g]) == VISUAL_GROUP]
        self.parts: list[VisualPart] = []
        kept = []
        for g in self._geoms:
            part = self._part(g)
            if part is not None:
                self.parts.append(part)
                kept.append(g)
        self._geoms = kept

    def _part(self, g: int) -> VisualPart | None:
        mj, model = self._mj, self._model
        if int(model.geom_type[g]) == mj.mjtGeom.mjGEOM_MESH:
            mid = int(model.geom_dataid[g])
            va, vn = int(model.mesh_vertadr[mid]), int(model.mesh_vertnum[mid])
            fa, fn = int(model.mesh_faceadr[mid]), int(model.mesh_facenum[mid])
            v, f = np.asarray(model.mesh_vert[va : va + vn], np.float32), np.asarray(model.mesh_face[fa : fa + fn], np.uint32)
        else:
            m = _primitive(int(model.geom_type[g]), np.asarray(model.geom_size[g], float))
            if m is None:
                return None
            v, f = np.asarray(m.vertices, np.float32), np.asarray(m.faces, np.uint32)
        mat = int(model.geom_matid[g])
        rgba = np.asarray(model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[g], float)
        name = mj.mj_id2name(model, mj.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
        return VisualPart(f"gripper/{name}", v, f, tuple(round(float(c) * 255) for c in np.clip(rgba[:3], 0.0, 1.0)))

    def poses(self, k: int, flange: np.ndarray) -> np.ndarray:
        """(P, 4, 4) world pose of each visual part at frame ``k`` with the arm's flange body at ``flange`` (4, 4)."""
        d = self._data
        d.qpos[:] = self._model.qpos0
        for adr, values in self._qpos:
            d.qpos[adr] = values[k]
        self._mj.mj_kinematics(self._model, d)
        out = np.empty((len(self._geoms), 4, 4))
        for i, g in enumerate(self._geoms):
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = d.geom_xmat[g].reshape(3, 3), d.geom_xpos[g]
            out[i] = flange @ T
        return out
