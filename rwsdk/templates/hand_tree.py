"""A hand model's kinematic tree at q = 0, the same for a URDF and an MJCF: what the hand scan and calibration read.

Links are URDF links or MJCF bodies; every pose, joint axis and anchor is in one frame (the URDF's root link, the MJCF's
world body) at q = 0 (every joint at zero). The URDF side needs no kinematics library
(:class:`rwsdk.templates.urdf_tree.UrdfTree`); the MJCF side reads a model MuJoCo compiled (:func:`from_mjmodel`),
so compiler defaults, ``childclass`` and mesh frames are MuJoCo's own.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import FileFormatError
from rwsdk.templates.urdf_scan import ACTUATED, Joint
from rwsdk.templates.urdf_tree import UrdfTree, geometry_points, vec3


@dataclass(frozen=True)
class TreeJoint(Joint):
    """An actuated :class:`Joint` (the link it moves is ``child``) with its unit ``axis`` (3,) and ``anchor`` (3,) [m],
    a point on the axis, both in the root frame at q = 0."""

    axis: NDArray[np.float64]
    anchor: NDArray[np.float64]


@dataclass(frozen=True)
class HandTree:
    """Links (file order), each link's parent link and neutral pose (4, 4) in the root frame, the actuated joints
    (file order), named points (MJCF sites: name -> (link, xyz in the link frame)), mimic couplings
    ``(joint, driver, multiplier, offset)`` and a function giving a link's geometry points (N, 3) in its own frame."""

    robot_name: str
    format: str
    links: tuple[str, ...]
    parent: dict[str, str | None]
    pose: dict[str, NDArray[np.float64]]
    joints: tuple[TreeJoint, ...]
    mimic: tuple[tuple[str, str, float, float], ...] = ()
    sites: dict[str, tuple[str, NDArray[np.float64]]] = field(default_factory=dict)
    geometry: Callable[[str], NDArray[np.float64]] = field(default=lambda link: np.zeros((0, 3)), repr=False)

    @property
    def root(self) -> str:
        return next(lk for lk in self.links if self.parent[lk] is None)

    def moved_by(self, link: str) -> list[TreeJoint]:
        """The actuated joints that move ``link`` itself relative to its parent (empty: rigidly attached)."""
        return [j for j in self.joints if j.child == link]

    def path(self, link: str) -> list[str]:
        """The links from the root to ``link`` (both included)."""
        out: list[str] = []
        cur: str | None = link
        while cur is not None:
            out.append(cur)
            cur = self.parent[cur]
        return out[::-1]

    def chain(self, link: str) -> list[TreeJoint]:
        """The actuated joints from the root to ``link``, root first."""
        return [j for lk in self.path(link) for j in self.moved_by(lk)]

    def moving_link(self, link: str) -> str:
        """The nearest link at or above ``link`` that an actuated joint moves (the root when none does)."""
        for lk in reversed(self.path(link)):
            if self.moved_by(lk):
                return lk
        return self.root

    def in_link(self, link: str, points: NDArray[np.float64], frame: str) -> NDArray[np.float64]:
        """``points`` (N, 3) given in ``link``'s frame, expressed in ``frame``'s (q = 0, rigid between them)."""
        T = np.linalg.inv(self.pose[frame]) @ self.pose[link]
        return np.asarray(points, float) @ T[:3, :3].T + T[:3, 3]

    def children(self, link: str) -> list[str]:
        return [lk for lk in self.links if self.parent[lk] == link]

    def rigid_with(self, link: str) -> list[str]:
        """``link`` and the links below it attached without an actuated joint."""
        out = [link]
        for c in self.children(link):
            if not self.moved_by(c):
                out += self.rigid_with(c)
        return out


def _urdf_axes(robot: ET.Element, path: Path) -> dict[str, NDArray[np.float64]]:
    out = {}
    for j in robot.findall("joint"):
        a = vec3(j.find("axis"), "xyz", path, "1 0 0")
        n = float(np.linalg.norm(a))
        if n == 0.0:
            raise FileFormatError(path, f"joint {j.get('name')!r}: <axis xyz> is the zero vector")
        out[j.get("name", "")] = a / n
    return out


def _urdf_mimics(robot: ET.Element, path: Path) -> tuple[tuple[str, str, float, float], ...]:
    out = []
    for j in robot.findall("joint"):
        m = j.find("mimic")
        if m is None:
            continue
        try:
            mult, off = float(m.get("multiplier", "1")), float(m.get("offset", "0"))
        except ValueError:
            raise FileFormatError(path, f"joint {j.get('name')!r}: <mimic> multiplier / offset is not a number") from None
        if not m.get("joint"):
            raise FileFormatError(path, f"joint {j.get('name')!r}: <mimic> has no joint attribute")
        out.append((j.get("name", ""), m.get("joint", ""), mult, off))
    return tuple(out)


def from_urdf(robot: ET.Element, path: Path, mesh_file: Callable[[str], Path]) -> HandTree:
    """The tree of URDF ``robot`` (``mesh_file`` maps a mesh filename to the file to read, resolved confined).

    Raises:
        FileFormatError: several roots, a cycle, a malformed origin / axis / mimic.
    """
    tree = UrdfTree(robot, path)
    axes = _urdf_axes(robot, path)
    joints = []
    for j in tree.joints:
        if j.type not in ACTUATED:
            continue
        T = tree.pose[j.child]
        joints.append(TreeJoint(j.name, j.type, j.parent, j.child, j.lower, j.upper, T[:3, :3] @ axes[j.name], T[:3, 3].copy()))
    parent: dict[str, str | None] = {lk: (tree.by_child[lk].parent if lk in tree.by_child else None) for lk in tree.links}

    def geometry(link: str) -> NDArray[np.float64]:
        return geometry_points(tree, [link], link, mesh_file)[0]

    return HandTree(robot.get("name", path.stem), "urdf", tuple(tree.links), parent, dict(tree.pose), tuple(joints),
                    _urdf_mimics(robot, path), {}, geometry)  # fmt: skip


def urdf_joints(tree: HandTree) -> tuple[Joint, ...]:
    """The actuated joints as :class:`rwsdk.templates.urdf_scan.Joint` (name, type, parent, child, limits)."""
    return tuple(Joint(j.name, j.type, j.parent, j.child, j.lower, j.upper) for j in tree.joints)


def _primitive_points(gtype: int, size: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, 3) extreme points of a MuJoCo primitive geom in its own frame (type ids: mjtGeom; plane / hfield: none)."""
    axes = np.vstack([np.eye(3), -np.eye(3)])
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    if gtype == 2:  # sphere
        return axes * size[0]
    if gtype in (3, 5):  # capsule, cylinder: radius size[0], half-length size[1] along z
        cap = size[0] if gtype == 3 else 0.0
        ring = np.array([[c * size[0], s * size[0], 0.0] for c, s in ((1, 0), (-1, 0), (0, 1), (0, -1))])
        ends = [[0.0, 0.0, size[1] + cap], [0.0, 0.0, -size[1] - cap]]
        return np.vstack([ring + [0, 0, size[1]], ring - [0, 0, size[1]], ends])
    if gtype == 4:  # ellipsoid
        return axes * size
    if gtype == 6:  # box: half-extents
        return corners * size
    return np.zeros((0, 3))


def _quat_wxyz_to_matrix(q: NDArray[np.float64]) -> NDArray[np.float64]:
    from scipy.spatial.transform import Rotation

    return Rotation.from_quat(np.asarray(q, float), scalar_first=True).as_matrix()


def from_mjmodel(model: Any, path: Path, robot_name: str = "") -> HandTree:
    """The tree of a compiled MuJoCo model (bodies as links, hinge joints; the world body left out).

    Raises:
        FileFormatError: a joint that is not a hinge (the generic hand drives revolute joints only), an unnamed body
            that carries a joint or geometry, or two bodies with the same name.
    """
    import mujoco

    m = model
    d = mujoco.MjData(m)
    d.qpos[:] = 0.0
    mujoco.mj_kinematics(m, d)
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or "" for b in range(m.nbody)]
    for b in range(1, m.nbody):
        if not names[b]:
            names[b] = f"body{b}"  # a pure grouping body (no joint); named for the tree only, never a spec frame
    if len(set(names[1:])) != m.nbody - 1:
        raise FileFormatError(path, "two MJCF bodies share a name (the spec names frames by body name)")
    links = tuple(names[1:])
    parent = {names[b]: (names[m.body_parentid[b]] if m.body_parentid[b] > 0 else None) for b in range(1, m.nbody)}
    pose = {}
    for b in range(1, m.nbody):
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = d.xmat[b].reshape(3, 3), d.xpos[b]
        pose[names[b]] = T
    joints = []
    hinge = int(mujoco.mjtJoint.mjJNT_HINGE)
    for j in range(m.njnt):
        jname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}"
        b = int(m.jnt_bodyid[j])
        if int(m.jnt_type[j]) != hinge:
            kind = {0: "free", 1: "ball", 2: "slide"}.get(int(m.jnt_type[j]), "?")
            raise FileFormatError(path, f"joint {jname!r} ({kind}): the generic hand drives hinge (revolute) joints only")
        if names[b].startswith("body") and not mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b):
            raise FileFormatError(path, f"joint {jname!r} is in an unnamed body: name it (the spec names frames by body)")
        lo, hi = (float(m.jnt_range[j][0]), float(m.jnt_range[j][1])) if m.jnt_limited[j] else (None, None)
        par = names[m.body_parentid[b]] if m.body_parentid[b] > 0 else names[b]
        joints.append(TreeJoint(jname, "revolute", par, names[b], lo, hi, d.xaxis[j].copy(), d.xanchor[j].copy()))
    mimic = []
    for e in range(m.neq):
        if int(m.eq_type[e]) != int(mujoco.mjtEq.mjEQ_JOINT) or m.eq_obj2id[e] < 0:
            continue
        a, b_ = (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, int(i)) for i in (m.eq_obj1id[e], m.eq_obj2id[e]))
        c = np.asarray(m.eq_data[e][:5], float)
        if np.abs(c[2:]).max() > 1e-12:
            raise FileFormatError(path, f"equality joint {a!r} = poly({b_!r}) is not linear: the generic hand needs q = a q' + b")
        mimic.append((a, b_, float(c[1]), float(c[0])))
    sites = {}
    for s in range(m.nsite):
        sname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SITE, s)
        if sname:
            b = int(m.site_bodyid[s])
            sites[sname] = (names[b], np.asarray(m.site_pos[s], float).copy())

    def geometry(link: str) -> NDArray[np.float64]:
        b = names.index(link)
        pts = []
        for g in range(m.ngeom):
            if m.geom_bodyid[g] != b:
                continue
            R, p = _quat_wxyz_to_matrix(m.geom_quat[g]), np.asarray(m.geom_pos[g], float)
            if int(m.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_MESH):
                k = int(m.geom_dataid[g])
                local = np.asarray(m.mesh_vert[m.mesh_vertadr[k] : m.mesh_vertadr[k] + m.mesh_vertnum[k]], float)
            else:
                local = _primitive_points(int(m.geom_type[g]), np.asarray(m.geom_size[g], float))
            pts.append(local @ R.T + p)
        return np.vstack(pts) if pts else np.zeros((0, 3))

    return HandTree(robot_name or path.stem, "mjcf", links, parent, pose, tuple(joints), tuple(mimic), sites, geometry)
