"""A robot's visual meshes posed frame by frame, from the embodiment's :class:`~rwsdk.kinematics.posed.PosedModel`.

Every embodiment kind offers ``posed_model(trajectory)``: its model file, the world pose of the model's root body
and the file's joint values per frame (an arm: its base and joints; a hand: its palm poses and fingers; a humanoid:
its floating base and joints; an arm + hand composite: the arm's file with the hand's attached). The file is parsed
here with its VISUAL geometry (Pinocchio, as the embodiments' own kinematics); joints the posed model does not name
stay at the file's neutral value. A part's pose at frame k is ``root_poses[k] @ inv(T_root) @ T_part``, ``T_root``
and ``T_part`` the root body's and the part's placements in the file's own frame, so the model sits where the
embodiment's forward kinematics put it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from rwsdk.errors import FileFormatError, ValidationError


@dataclass(frozen=True)
class VisualPart:
    """One visual geometry of a robot.

    Attributes:
        name: the geometry's name in the model file (prefixed by the file's stem for an attached model).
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


class _FileVisual:
    """The visual geometry of one posed model file and its parts' poses at a frame."""

    def __init__(self, posed: Any, prefix: str) -> None:
        import pinocchio as pin

        from rwsdk.kinematics.loading import search_dirs

        self.posed = posed
        path = str(posed.source_path)
        dirs = list(search_dirs(posed.source_path, tuple(posed.package_dirs)))  # as the embodiments' own loader
        try:
            if posed.source_format == "mjcf":
                full = pin.buildModelFromMJCF(path)
                visual = pin.buildGeomFromMJCF(full, path, pin.VISUAL)
            else:
                full = pin.buildModelFromUrdf(path)
                visual = pin.buildGeomFromUrdf(full, path, pin.VISUAL, package_dirs=dirs)
        except Exception as exc:  # pinocchio raises ValueError / RuntimeError with the parser message
            raise FileFormatError(path, f"visual geometry cannot be loaded: {exc}") from exc
        if visual.ngeoms == 0:
            raise FileFormatError(path, "the model has no visual geometry")
        self._pin, self._full, self._visual = pin, full, visual
        self._data, self._gdata = full.createData(), visual.createData()
        self._root = next(
            i for i, f in enumerate(full.frames) if f.type == pin.FrameType.BODY and f.parentJoint <= 1 and f.name != "universe"
        )
        self._q_ref = pin.neutral(full)
        self._columns = [(self._index(name), values) for name, values in posed.joints.items()]
        self.parts: list[VisualPart] = []
        for g in visual.geometryObjects:
            v, f = _mesh_of(g)
            rgb = np.clip(np.asarray(g.meshColor, float)[:3], 0.0, 1.0)
            rgb = np.array([0.85, 0.85, 0.85]) if np.all(rgb == 0.0) else rgb  # no colour in the file: light grey
            self.parts.append(VisualPart(f"{prefix}{g.name}", v, f, tuple(round(float(c) * 255) for c in rgb)))

    def _index(self, joint: str) -> tuple[int, int]:
        """(configuration index, nq) of a 1-DoF joint of the file (nq 2: a continuous joint, cos / sin)."""
        jid = self._full.getJointId(joint)
        if jid >= self._full.njoints or self._full.joints[jid].nq not in (1, 2):
            raise ValidationError(
                f"{self.posed.name} joint {joint!r}", f"a 1-DoF joint of {self.posed.source_path.name}", "not found"
            )
        return int(self._full.joints[jid].idx_q), int(self._full.joints[jid].nq)

    def _pose(self, k: int) -> None:
        q = self._q_ref.copy()
        for (i, nq), values in self._columns:
            if nq == 1:
                q[i] = values[k]
            else:
                q[i], q[i + 1] = np.cos(values[k]), np.sin(values[k])
        self._pin.framesForwardKinematics(self._full, self._data, q)
        self._pin.updateGeometryPlacements(self._full, self._data, self._visual, self._gdata)

    def _world(self, k: int) -> np.ndarray:
        """(4, 4) caller frame <- the file's frame at frame k (after :meth:`_pose`)."""
        return np.asarray(self.posed.root_poses[k]) @ np.linalg.inv(np.asarray(self._data.oMf[self._root].homogeneous))

    def poses(self, k: int) -> np.ndarray:
        self._pose(k)
        world = self._world(k)
        return np.stack([world @ np.asarray(M.homogeneous) for M in self._gdata.oMg])

    def frame_pose(self, k: int, frame: str) -> np.ndarray | None:
        fid = self._full.getFrameId(frame)
        if fid >= self._full.nframes:
            return None
        self._pose(k)
        return self._world(k) @ np.asarray(self._data.oMf[fid].homogeneous)


class RobotVisual:
    """Visual parts of a posed model (with its attached ones) and their (4, 4) poses at each of its frames."""

    def __init__(self, posed: Any, gripper: tuple[str, Any] | None = None, tcp: tuple[str, np.ndarray] | None = None) -> None:
        """``posed``: a :class:`rwsdk.kinematics.posed.PosedModel` (``embodiment.posed_model(trajectory)``);
        ``gripper``: (flange frame, :class:`rwsdk_viewer.gripper_visual.GripperVisual`) for a gripper the
        simulator composes onto the arm (not in the model file), drawn on that frame; ``tcp``: (flange frame,
        (4, 4) TCP offset [m]) of the trajectory's TCP definition (an arm's, a composite's arm: ``ee_poses`` are
        ``flange @ offset``), for :meth:`tcp_pose`."""
        self.posed = posed
        self.tcp = None if tcp is None else (str(tcp[0]), np.asarray(tcp[1], float))
        self._files = [_FileVisual(p, "" if i == 0 else f"{p.source_path.stem}/") for i, p in enumerate(posed.parts)]
        self.parts: list[VisualPart] = [part for f in self._files for part in f.parts]
        self.gripper = gripper
        if gripper is not None:
            self.parts += gripper[1].parts

    @property
    def num_frames(self) -> int:
        return int(self.posed.num_frames)

    def _check(self, k: int) -> int:
        if not 0 <= int(k) < self.num_frames:
            raise ValidationError(f"{self.posed.name} frame", f"an index in [0, {self.num_frames})", repr(k))
        return int(k)

    def poses(self, k: int) -> np.ndarray:
        """(P, 4, 4) pose of every part in the caller's frame at trajectory frame ``k``."""
        k = self._check(k)
        poses = [f.poses(k) for f in self._files]
        if self.gripper is not None:
            poses.append(self.gripper[1].poses(k, self.frame_pose(k, self.gripper[0])))
        return np.concatenate(poses)

    def tcp_pose(self, k: int) -> np.ndarray | None:
        """(4, 4) the TCP at frame ``k`` by this model's forward kinematics of the trajectory's joints (the drawn
        flange times the TCP offset), or None without a TCP definition (hands, humanoids: their ``ee_poses``)."""
        if self.tcp is None:
            return None
        return self.frame_pose(k, self.tcp[0]) @ self.tcp[1]

    def frame_pose(self, k: int, frame: str) -> np.ndarray:
        """(4, 4) pose of the model frame ``frame`` (a link or body of any of the files) at frame ``k``, for checks
        against the embodiment's kinematics."""
        k = self._check(k)
        for f in self._files:
            pose = f.frame_pose(k, frame)
            if pose is not None:
                return pose
        raise ValidationError(f"{self.posed.name} frame", "a frame of the model files", repr(frame))
