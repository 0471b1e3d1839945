"""A robot's visual meshes posed by a joint vector, from its :class:`~rwsdk.kinematics.RobotModel`.

The model's own Pinocchio model is reduced (locked joints removed) and carries collision geometry
only, so the full model is parsed again from ``model.source_path`` with its VISUAL geometry; the
controlled joints take ``q`` and every locked joint its ``model.locked_values`` value. Poses are in
the caller's frame: the model's ``base_pose`` is applied, as in ``model.fk``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from rwsdk.errors import FileFormatError, ValidationError


@dataclass(frozen=True)
class VisualPart:
    """One visual geometry of a robot.

    Attributes:
        name: the geometry's name in the model file.
        vertices: (V, 3) [m] in the geometry's own frame (mesh scale applied).
        faces: (F, 3) vertex indices.
        color: (3,) RGB in 0..255.
    """

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    color: tuple[int, int, int]


def _mesh_of(geom: Any) -> tuple[np.ndarray, np.ndarray]:
    """(V, 3) vertices [m] and (F, 3) faces of a Pinocchio GeometryObject (mesh file or coal primitive)."""
    import trimesh

    shape = geom.geometry
    kind = type(shape).__name__
    if kind == "Box":
        m = trimesh.creation.box(extents=2.0 * np.asarray(shape.halfSide))
    elif kind == "Sphere":
        m = trimesh.creation.icosphere(subdivisions=2, radius=float(shape.radius))
    elif kind == "Cylinder":
        m = trimesh.creation.cylinder(radius=float(shape.radius), height=2.0 * float(shape.halfLength), sections=24)
    elif kind == "Capsule":
        m = trimesh.creation.capsule(radius=float(shape.radius), height=2.0 * float(shape.halfLength), count=[16, 16])
    elif geom.meshPath:
        try:
            m = trimesh.load(geom.meshPath, force="mesh")
        except Exception as exc:  # trimesh raises ValueError / KeyError / OSError on unreadable files
            raise FileFormatError(geom.meshPath, f"visual mesh of {geom.name!r} cannot be read: {exc}") from exc
        m.apply_scale(np.asarray(geom.meshScale, float))
    else:
        raise ValidationError(f"visual geometry {geom.name!r}", "a mesh file or a box/sphere/cylinder/capsule", kind)
    return np.asarray(m.vertices, np.float32), np.asarray(m.faces, np.uint32)


class RobotVisual:
    """Visual parts of ``model`` and their (4, 4) poses for a joint vector ``q`` (n,) [rad or m]."""

    def __init__(self, model: Any, base_pose: Any = None) -> None:
        """``base_pose``: (4, 4) where this trajectory put the robot's base (``metadata["base_pose"]`` of a
        trajectory retargeted with a per-demo base placement); default the model's own ``base_pose``."""
        import pinocchio as pin

        self.model = model
        path = model.source_path
        try:
            if model.source_format == "mjcf":
                full = pin.buildModelFromMJCF(path)
                visual = pin.buildGeomFromMJCF(full, path, pin.VISUAL)
            else:
                full = pin.buildModelFromXML(model.urdf_xml)
                visual = pin.buildGeomFromUrdfString(full, model.urdf_xml, pin.VISUAL, package_dirs=list(model.package_dirs))
        except Exception as exc:  # pinocchio raises ValueError / RuntimeError with the parser message
            raise FileFormatError(path, f"visual geometry cannot be loaded: {exc}") from exc
        if visual.ngeoms == 0:
            raise FileFormatError(path, "the model has no visual geometry")
        self._pin, self._full, self._visual = pin, full, visual
        self._data, self._gdata = full.createData(), visual.createData()
        self._q_index = [self._index(n) for n in model.joint_names]
        self._q_ref = pin.neutral(full).copy()
        for name, value in model.locked_values.items():
            self._q_ref[self._index(name)] = value
        self._base = np.asarray(model.base_pose if base_pose is None else base_pose, float)
        if self._base.shape != (4, 4) or not np.isfinite(self._base).all():
            raise ValidationError(f"{model.name} base_pose", "a finite (4, 4) pose", repr(np.shape(base_pose)))
        self.parts: list[VisualPart] = []
        for g in visual.geometryObjects:
            v, f = _mesh_of(g)
            rgb = np.clip(np.asarray(g.meshColor, float)[:3], 0.0, 1.0)
            rgb = np.array([0.85, 0.85, 0.85]) if np.all(rgb == 0.0) else rgb  # no colour in the file: light grey
            self.parts.append(VisualPart(g.name, v, f, tuple(round(float(c) * 255) for c in rgb)))

    def _index(self, joint: str) -> int:
        jid = self._full.getJointId(joint)
        if jid >= self._full.njoints or self._full.joints[jid].nq != 1:
            raise ValidationError(f"{self.model.name} joint {joint!r}", "a 1-DoF joint of the visual model", "not found")
        return int(self._full.joints[jid].idx_q)

    def joint_index(self, joint_names: tuple[str, ...]) -> tuple[int, list[int], list[int]]:
        """(len(joint_names), columns of q, configuration indices) for the ``joint_names`` the visual model has.

        A trajectory may carry joints the model file lacks (e.g. a gripper the embodiment adds for
        simulation): those are not drawn, and a UserWarning names them.
        """
        names = set(self._full.names)
        missing = [n for n in joint_names if n not in names]
        if missing:
            warnings.warn(
                f"{self.model.name}: joints {missing} are not in {self.model.source_path}; not drawn", UserWarning, stacklevel=2
            )
        cols = [k for k, n in enumerate(joint_names) if n in names]
        return len(joint_names), cols, [self._index(joint_names[k]) for k in cols]

    def poses(self, q: np.ndarray, index: tuple[int, list[int], list[int]] | None = None) -> np.ndarray:
        """(P, 4, 4) pose of every part in the caller's frame at q (n,) [rad or m].

        ``index`` (from :meth:`joint_index`) places q's entries; default: q in ``model.joint_names`` order.
        """
        n, cols, where = (len(self._q_index), list(range(len(self._q_index))), self._q_index) if index is None else index
        q = np.asarray(q, float)
        if q.shape != (n,) or not np.all(np.isfinite(q)):
            raise ValidationError("q", f"({n},) finite joint vector", f"shape {q.shape}")
        q_full = self._q_ref.copy()
        q_full[where] = q[cols]
        self._pin.forwardKinematics(self._full, self._data, q_full)
        self._pin.updateGeometryPlacements(self._full, self._data, self._visual, self._gdata)
        return np.stack([self._base @ np.asarray(M.homogeneous) for M in self._gdata.oMg])

    def frame_pose(self, q: np.ndarray, frame: str) -> np.ndarray:
        """(4, 4) pose of the model frame ``frame`` in the caller's frame at q (for checks against ``model.fk``)."""
        self.poses(q)
        fid = self._full.getFrameId(frame)
        if fid >= self._full.nframes:
            raise ValidationError(f"{self.model.name} frame", "a frame of the model", repr(frame))
        return self._base @ np.asarray(self._pin.updateFramePlacement(self._full, self._data, fid).homogeneous)
