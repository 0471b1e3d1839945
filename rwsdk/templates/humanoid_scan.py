"""Reading a humanoid URDF for the humanoid template: pelvis, legs, feet, sole corners, torso, arms, body map.

Everything is found from the joint tree and the link origins at the neutral pose (every joint at 0), in
the root link's frame, which the generic humanoid (rwsdk.embodiments.humanoid) needs to be x forward, y left, z up (ROS REP 103):

- pelvis: the link rigidly attached to the root (through fixed joints) with the most actuated child joints;
- legs: the two actuated subtrees hanging from the pelvis whose lowest link is lowest, left / right by the
  sign of y; each leg's chain follows its actuated subtree down to the last actuated joint, whose link is
  the foot (and the ankle point);
- arms: per side (|y| beyond half the hip half-width), the lateral subtree of the upper body with the most
  actuated joints; its chain stops where the tree branches (a palm with fingers) or ends; the torso is the
  link the arms hang from;
- joints of a chain are grouped by position (joints closer than 8 % of the chain's length are one joint
  centre, like a 3-axis hip): knee / elbow = the group after the first nearest half the chain's length;
  hip / shoulder = of the groups before it within a quarter of the thigh / upper arm length below the
  highest, the one farthest from the mid-plane; ankle = the last group; wrist = the group after the elbow
  whose distance to it is nearest the upper arm's length (the arm's end link when it has no wrist joint);
- sole corners: the bottom face of the bounding box of the foot's collision geometry (else visual), in the
  foot frame; without geometry a documented default (:data:`DEFAULT_SOLE`).

What cannot be found is ``None`` here: the template writes it as a placeholder the author must fill.
"""

from __future__ import annotations

import itertools
import re
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import FileFormatError
from rwsdk.templates.urdf_scan import ACTUATED, Joint
from rwsdk.templates.urdf_tree import UrdfTree, geometry_points

DEFAULT_SOLE = np.array([[-0.05, 0.05, 0.0], [-0.05, -0.05, 0.0], [0.15, 0.05, 0.0], [0.15, -0.05, 0.0]])
"""(4, 3) [m] sole corners in the foot frame when the foot has no geometry: a 0.2 x 0.1 m sole at the foot
frame's origin height, reaching 0.15 m forward and 0.05 m back."""
CLUSTER = 0.08  # joints closer than this fraction of their chain's length are one joint centre
SIDES = ("left", "right")
_LEFT = re.compile(r"(^|[_\-.\d])(l|left)([_\-.\d]|$)|^L(?=[A-Z])|left", re.IGNORECASE)
_RIGHT = re.compile(r"(^|[_\-.\d])(r|right)([_\-.\d]|$)|^R(?=[A-Z])|right", re.IGNORECASE)
Point = tuple[str | None, NDArray[np.float64]]  # (link or None: not found, offset (3,) [m] in it)


@dataclass(frozen=True)
class Foot:
    """A detected foot: ``frame`` link (None: not found), corners (4, 3) [m] in it, how they were found."""

    frame: str | None
    corners: NDArray[np.float64]
    how: str


@dataclass(frozen=True)
class HumanoidScan:
    """What the humanoid template needs of a URDF.

    Attributes:
        robot_name: the ``<robot name>``; root: the root link; pelvis / torso: base and torso links (None: not found).
        joints: the actuated joints, in file order.
        points: human joint (rwsdk.embodiments.humanoid.spec.HUMAN_JOINTS) -> :data:`Point`.
        feet: side -> :class:`Foot`; notes: what was detected how, for the README.
    """

    robot_name: str
    root: str
    pelvis: str | None
    torso: str | None
    joints: tuple[Joint, ...]
    points: dict[str, Point]
    feet: dict[str, Foot]
    notes: tuple[str, ...]


def _groups(tree: UrdfTree, chain: list[Joint]) -> list[list[Joint]]:
    """Consecutive joints of ``chain`` grouped by joint centre (see the module docstring)."""
    pts = [tree.pos(j.child) for j in chain]
    length = sum(float(np.linalg.norm(b - a)) for a, b in itertools.pairwise(pts))
    groups: list[list[Joint]] = []
    for j, p in zip(chain, pts, strict=True):
        if groups and np.linalg.norm(p - tree.pos(groups[-1][0].child)) <= CLUSTER * length:
            groups[-1].append(j)
        else:
            groups.append([j])
    return groups


def _at(tree: UrdfTree, group: list[Joint]) -> NDArray[np.float64]:
    return tree.pos(group[-1].child)


def _middle(tree: UrdfTree, groups: list[list[Joint]], end: NDArray[np.float64], include_last: bool) -> int | None:
    """Index of the group after the first (and before the last unless ``include_last``) nearest half the path
    length from the first group to ``end`` (3,) [m]; None when there is none."""
    inner = range(1, len(groups) if include_last else len(groups) - 1)
    if not inner:
        return None
    pts = np.array([_at(tree, g) for g in groups] + [end])
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    return min(inner, key=lambda i: abs(arc[i] - arc[-1] / 2))


def _proximal(tree: UrdfTree, groups: list[list[Joint]], middle: int, y0: float) -> str:
    """The hip / shoulder link: of the groups before ``middle`` (the knee / elbow) lying within a quarter of the
    limb segment's length below the highest of them, the one farthest from the mid-plane ``y = y0`` [m]."""
    pts = [_at(tree, g) for g in groups[:middle]]
    segment = float(np.linalg.norm(_at(tree, groups[middle]) - pts[0]))
    top = max(p[2] for p in pts)
    near = [i for i, p in enumerate(pts) if p[2] >= top - segment / 4]
    return groups[max(near, key=lambda i: abs(pts[i][1] - y0))][-1].child


def _check_side(tree: UrdfTree, side: str, chain: list[Joint]) -> None:
    """The names of a limb found at ``side`` (by the sign of y) do not say the other side."""
    names = [j.name for j in chain] + [j.child for j in chain]
    left = sum(bool(_LEFT.search(n)) and not _RIGHT.search(n) for n in names)
    right = sum(bool(_RIGHT.search(n)) and not _LEFT.search(n) for n in names)
    named = "left" if left > right else "right" if right > left else side
    if named != side:
        raise FileFormatError(
            tree.path,
            f"the limb {chain[0].name!r}..{chain[-1].name!r} is named {named} but lies at {'+' if side == 'left' else '-'}y "
            f"of the root link {tree.root!r}: the generic humanoid (rwsdk.embodiments.humanoid) needs a root frame "
            "with x forward, y left, z up (REP 103)",
        )


def _foot(tree: UrdfTree, link: str, mesh_file: Callable[[str], Path]) -> Foot:
    """The foot frame (a link of the foot's rigid body whose neutral axes are the root's) and its sole corners."""
    aligned = [lk for lk in tree.rigid(link) if np.allclose(tree.pose[lk][:3, :3], np.eye(3), atol=1e-4)]
    if not aligned:
        return Foot(None, DEFAULT_SOLE, "no link of the foot has the root's axes at the neutral pose")
    pts, tag = geometry_points(tree, tree.rigid(link), aligned[0], mesh_file)
    if not len(pts):
        return Foot(aligned[0], DEFAULT_SOLE, "the default sole: the foot has no collision or visual geometry")
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    corners = np.array([[lo[0], hi[1], lo[2]], [lo[0], lo[1], lo[2]], [hi[0], hi[1], lo[2]], [hi[0], lo[1], lo[2]]])
    return Foot(aligned[0], corners, f"bottom of the bounding box of the foot's {tag} geometry")


def _leg(
    tree: UrdfTree, side: str, first: Joint, y0: float, mesh_file: Callable[[str], Path]
) -> tuple[dict[str, Point], Foot, str]:
    """Body points (hip, knee, ankle, toe), foot and note of the leg starting at joint ``first``."""
    zero = np.zeros(3)
    chain, _ = tree.chain(first)
    _check_side(tree, side, chain)
    groups = _groups(tree, chain)
    foot_link = chain[-1].child
    knee = _middle(tree, groups, tree.pos(foot_link), include_last=False)
    foot = _foot(tree, foot_link, mesh_file)
    c = foot.corners
    toe = np.array([c[:, 0].max() - 0.1 * np.ptp(c[:, 0]), c[:, 1].mean(), c[:, 2].min() + 0.005])
    points: dict[str, Point] = {
        f"{side}_hip": (groups[0][-1].child if knee is None else _proximal(tree, groups, knee, y0), zero),
        f"{side}_knee": (None if knee is None else groups[knee][-1].child, zero),
        f"{side}_ankle": (foot_link, zero),
        f"{side}_toe": (foot.frame, toe if foot.frame else zero),
    }
    return points, foot, f"{side} leg: {len(chain)} actuated joints from `{first.name}` to the foot `{foot_link}`"


def _arm(tree: UrdfTree, side: str, first: Joint, y0: float) -> tuple[dict[str, Point], str]:
    """Body points (shoulder, elbow, wrist) and note of the arm starting at joint ``first``."""
    zero = np.zeros(3)
    chain, end = tree.chain(first)
    points: dict[str, Point] = {f"{side}_{k}": (None, zero) for k in ("shoulder", "elbow", "wrist")}
    note = f"{side} arm: {len(chain)} actuated joints from `{first.name}`, ending at `{end}`"
    if not chain:
        return points, note
    _check_side(tree, side, chain)
    groups = _groups(tree, chain)
    tip = max(tree.rigid(end), key=lambda lk: np.linalg.norm(tree.pos(lk) - tree.pos(end)))  # the arm's farthest link
    elbow = _middle(tree, groups, tree.pos(tip), include_last=True)
    if elbow is None:
        return {**points, f"{side}_shoulder": (groups[0][-1].child, zero)}, note
    shoulder = _proximal(tree, groups, elbow, y0)
    at_elbow = _at(tree, groups[elbow])
    upper_arm = float(np.linalg.norm(at_elbow - tree.pos(shoulder)))
    after = groups[elbow + 1 :]
    if after:
        wrist: str | None = min(after, key=lambda g: abs(np.linalg.norm(_at(tree, g) - at_elbow) - upper_arm))[-1].child
    else:  # no wrist joint: the arm's farthest link, if it is away from the elbow
        wrist = tip if np.linalg.norm(tree.pos(tip) - at_elbow) > 0.2 * upper_arm else None
    points.update({f"{side}_shoulder": (shoulder, zero), f"{side}_elbow": (groups[elbow][-1].child, zero)})
    points[f"{side}_wrist"] = (wrist, zero)
    return points, note


def _lowest(tree: UrdfTree, j: Joint) -> float:
    return min(tree.pos(lk)[2] for lk in tree.subtree(j.child))


def _find_legs(tree: UrdfTree, base: list[str], pelvis: str) -> dict[str, Joint]:
    """side -> first joint of the two lowest actuated subtrees hanging from the pelvis, when they go down on both sides."""
    p0 = tree.pos(pelvis)
    limbs = [
        j for lk in base for j in tree.children[lk] if j.child not in base and tree.n_actuated(j.child) + (j.type in ACTUATED)
    ]
    low = sorted(limbs, key=lambda j: _lowest(tree, j))[:2]
    if len(low) < 2 or any(_lowest(tree, j) >= p0[2] or not tree.chain(j)[0] for j in low):
        return {}
    y = [tree.pos(tree.chain(j)[1])[1] - p0[1] for j in low]
    if y[0] * y[1] >= 0:
        return {}
    return {"left": low[0], "right": low[1]} if y[0] > 0 else {"left": low[1], "right": low[0]}


def _find_arms(tree: UrdfTree, legs: dict[str, Joint], pelvis: str) -> dict[str, Joint]:
    """side -> first joint of the upper body's lateral subtree with the most actuated joints, per side."""
    p0 = tree.pos(pelvis)
    hips = [abs(_at(tree, _groups(tree, tree.chain(j)[0])[0])[1] - p0[1]) for j in legs.values()]
    lateral = (min(hips) if hips else 0.05) / 2  # [m] an arm starts beyond half the hip half-width
    below_legs = {lk for j in legs.values() for lk in tree.subtree(j.child)}
    starts: dict[str, Joint] = {}

    def size(j: Joint) -> int:
        return tree.n_actuated(j.child) + (j.type in ACTUATED)

    for j in tree.joints:
        if j.child in below_legs or not size(j):
            continue
        y, y_parent = tree.pos(j.child)[1] - p0[1], tree.pos(j.parent)[1] - p0[1]
        if abs(y) > lateral >= abs(y_parent):
            side = "left" if y > 0 else "right"
            if side not in starts or size(j) > size(starts[side]):
                starts[side] = j
    return starts


def _common_ancestor(tree: UrdfTree, a: str, b: str) -> str:
    up = [a]
    while up[-1] in tree.by_child:
        up.append(tree.by_child[up[-1]].parent)
    while b not in up:
        b = tree.by_child[b].parent
    return b


def scan_humanoid(robot: ET.Element, path: Path, mesh_file: Callable[[str], Path]) -> HumanoidScan:
    """The pelvis, legs, feet, torso, arms and body map of the humanoid URDF ``robot`` (see the module docstring).

    Args:
        mesh_file: mesh URI of the URDF -> the file on disk (for the sole corners).

    Raises:
        FileFormatError: not a tree, a joint the generic humanoid cannot drive (continuous, floating, planar), or a root
            frame that is not x forward / y left (a limb named left at -y).
    """
    tree = UrdfTree(robot, path)
    bad = [f"{j.name} ({j.type})" for j in tree.joints if j.type not in ("revolute", "prismatic", "fixed")]
    if bad:
        raise FileFormatError(path, f"the generic humanoid drives revolute / prismatic joints (one coordinate each); found {bad}")
    actuated = tuple(j for j in tree.joints if j.type in ACTUATED)
    if not actuated:
        raise FileFormatError(path, "no actuated joint: not a humanoid")
    base = tree.rigid(tree.root)
    pelvis = max(base, key=lambda lk: sum(j.type in ACTUATED for j in tree.children[lk]))
    y0 = float(tree.pos(pelvis)[1])
    points: dict[str, Point] = {"pelvis": (pelvis, np.zeros(3))}
    points.update({f"{s}_{k}": (None, np.zeros(3)) for s in SIDES for k in ("hip", "knee", "ankle", "toe")})
    feet = {s: Foot(None, DEFAULT_SOLE, "no leg found") for s in SIDES}
    notes = [f"pelvis: `{pelvis}`, the link rigidly attached to the root with the most actuated joints"]
    legs = _find_legs(tree, base, pelvis)
    for side, first in legs.items():
        leg, feet[side], note = _leg(tree, side, first, y0, mesh_file)
        points.update(leg)
        notes.append(note)
    arms = _find_arms(tree, legs, pelvis)
    for side in SIDES:
        if side in arms:
            arm, note = _arm(tree, side, arms[side], y0)
            points.update(arm)
            notes.append(note)
        else:
            points.update({f"{side}_{k}": (None, np.zeros(3)) for k in ("shoulder", "elbow", "wrist")})
    parents = [arms[s].parent for s in SIDES if s in arms]
    torso = None if not parents else parents[0] if len(parents) == 1 else _common_ancestor(tree, *parents)
    if torso is not None:
        notes.append(f"torso: `{torso}`, the link the arms hang from")
    return HumanoidScan(robot.get("name", path.stem), tree.root, pelvis, torso, actuated, points, feet, tuple(notes))
