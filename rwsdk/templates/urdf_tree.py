"""A URDF's joint tree at the neutral pose (every joint at 0) and the points bounding its links' geometry.

Used by the robot templates to detect body parts by topology and position; no kinematics library needed.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import FileFormatError
from rwsdk.templates.urdf_scan import ACTUATED, Joint, joints_of


def _rot(rpy: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3, 3) URDF fixed-axis roll-pitch-yaw [rad]: Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])  # fmt: skip


def vec3(el: ET.Element | None, key: str, path: Path, default: str = "0 0 0") -> NDArray[np.float64]:
    """(3,) the numbers of attribute ``key`` of ``el`` (``default`` when absent); FileFormatError when malformed."""
    text = default if el is None else el.get(key, default)
    try:
        v = np.array([float(x) for x in text.split()])
    except ValueError:
        v = np.zeros(0)
    if v.shape != (3,) or not np.isfinite(v).all():
        raise FileFormatError(path, f"<{'origin' if el is None else el.tag} {key}={text!r}>: expected 3 finite numbers")
    return v


def pose_of(el: ET.Element | None, path: Path) -> NDArray[np.float64]:
    """(4, 4) the pose of an ``<origin xyz rpy>`` element (identity when None)."""
    T = np.eye(4)
    T[:3, :3] = _rot(vec3(el, "rpy", path))
    T[:3, 3] = vec3(el, "xyz", path)
    return T


class UrdfTree:
    """The joint tree of a URDF with every link's neutral pose (4, 4) in the root frame.

    Raises (at construction):
        FileFormatError: several roots, a cycle, an undefined or unconnected link, a malformed origin.
    """

    def __init__(self, robot: ET.Element, path: Path):
        self.path = path
        self.joints = joints_of(robot, path)
        self.links = [lk.get("name", "") for lk in robot.findall("link")]
        self.elements = {lk.get("name", ""): lk for lk in robot.findall("link")}
        self.by_child = {j.child: j for j in self.joints}
        self.children: dict[str, list[Joint]] = {lk: [] for lk in self.links}
        for j in self.joints:
            if j.parent not in self.children or j.child not in self.children:
                raise FileFormatError(path, f"joint {j.name!r} names a link that is not defined")
            self.children[j.parent].append(j)
        roots = [lk for lk in self.links if lk not in self.by_child]
        if len(roots) != 1:
            raise FileFormatError(path, f"expected one root link, found {roots}")
        self.root = roots[0]
        origins = {j.get("name"): pose_of(j.find("origin"), path) for j in robot.findall("joint")}
        self.pose = {self.root: np.eye(4)}
        stack = [self.root]
        while stack:
            link = stack.pop()
            for j in self.children[link]:
                if j.child in self.pose:
                    raise FileFormatError(path, f"the joint tree has a cycle at link {j.child!r}")
                self.pose[j.child] = self.pose[link] @ origins[j.name]
                stack.append(j.child)
        if len(self.pose) != len(self.links):
            raise FileFormatError(path, "some links are not connected to the root link")

    def pos(self, link: str) -> NDArray[np.float64]:
        """(3,) [m] origin of ``link`` at the neutral pose, in the root frame."""
        return self.pose[link][:3, 3]

    def rigid(self, link: str) -> list[str]:
        """``link`` and the links attached to it through fixed joints only (depth first)."""
        out = [link]
        for j in self.children[link]:
            if j.type == "fixed":
                out += self.rigid(j.child)
        return out

    def subtree(self, link: str) -> list[str]:
        """``link`` and every link below it (depth first)."""
        out = [link]
        for j in self.children[link]:
            out += self.subtree(j.child)
        return out

    def n_actuated(self, link: str) -> int:
        """Number of actuated joints below ``link``."""
        return sum(j.type in ACTUATED for lk in self.subtree(link) for j in self.children[lk])

    def chain(self, first: Joint) -> tuple[list[Joint], str]:
        """Actuated joints from ``first`` on while exactly one child subtree holds actuated joints; the end link."""
        out = [first] if first.type in ACTUATED else []
        link = first.child
        while True:
            nxt = [j for j in self.children[link] if j.type in ACTUATED or self.n_actuated(j.child)]
            if len(nxt) != 1:
                return out, link
            out += [nxt[0]] if nxt[0].type in ACTUATED else []
            link = nxt[0].child


def geometry_points(
    tree: UrdfTree, links: list[str], frame: str, mesh_file: Callable[[str], Path]
) -> tuple[NDArray[np.float64], str]:
    """(N, 3) [m] points of the collision (else visual) geometry of ``links`` in ``frame``, and which tag they came from."""
    inv = np.linalg.inv(tree.pose[frame])
    for tag in ("collision", "visual"):
        pts = []
        for lk in links:
            for g in tree.elements[lk].findall(tag):
                local = shape_points(g, tree.path, mesh_file)
                if local is None:
                    continue
                T = inv @ tree.pose[lk] @ pose_of(g.find("origin"), tree.path)
                pts.append(local @ T[:3, :3].T + T[:3, 3])
        if pts:
            return np.vstack(pts), tag
    return np.zeros((0, 3)), ""


def shape_points(g: ET.Element, path: Path, mesh_file: Callable[[str], Path]) -> NDArray[np.float64] | None:
    """(N, 3) [m] points bounding one ``<collision>`` / ``<visual>`` shape in its own frame (None: no shape)."""
    geo = g.find("geometry")
    shape = None if geo is None else next(iter(geo), None)
    if shape is None:
        return None
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    try:
        if shape.tag == "box":
            return corners * vec3(shape, "size", path) / 2
        if shape.tag == "sphere":
            return corners * float(shape.get("radius", ""))
        if shape.tag == "cylinder":
            r, h = float(shape.get("radius", "")), float(shape.get("length", ""))
            return corners * np.array([r, r, h / 2])
    except ValueError:
        raise FileFormatError(path, f"<{shape.tag}>: a size / radius / length is not a number") from None
    if shape.tag == "mesh" and shape.get("filename"):
        import trimesh

        file = mesh_file(shape.get("filename", ""))
        try:
            mesh = trimesh.load(str(file), force="mesh")
        except Exception as exc:  # trimesh raises many types for unreadable files
            raise FileFormatError(file, f"cannot read the mesh: {type(exc).__name__}: {exc}") from None
        if not isinstance(mesh, trimesh.Trimesh) or not len(mesh.vertices):
            raise FileFormatError(file, "not a triangle mesh with vertices")
        return np.asarray(mesh.vertices, dtype=np.float64) * vec3(shape, "scale", path, "1 1 1")
    return None
