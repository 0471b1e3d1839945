"""Reading a dexterous hand (URDF or MJCF, as a :class:`~rwsdk.templates.hand_tree.HandTree`) for the hand template:
palm, fingertip links and points, finger assignment, mimic joints, joints above the palm.

Fingertips are the leaf links below at least one actuated joint, one per finger (leaves hanging from the same last
actuated joint count once: the deepest is kept). The palm is the deepest link every finger hangs from; actuated
joints above it (a wrist) are locked at 0 in the spec (the arm or the floating wrist provides them). Fingers are
named from link names where every leaf has one (``thumb`` / ``th``, ``index`` / ``ff``, ``middle`` / ``mf``, ``ring``
/ ``rf``, ``pinky`` / ``little`` / ``lf``); otherwise the thumb is the leaf named like a thumb (else the last finger
in file order, as in the Allegro URDF) and the others take index, middle, ring, pinky along the line across their
bases starting at the thumb's end. ``fingertips`` overrides the detection.

The fingertip *point* of a finger: a ``*tip*`` MJCF site on it; else the leaf's origin when the leaf is a tip link
rigidly attached to the distal link (the Allegro's ``link_3.0_tip``); else the vertex of the distal link's geometry
farthest from its joint (the pad's far end).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import FileFormatError, ValidationError
from rwsdk.templates.hand_tree import HandTree, TreeJoint

FINGERS = ("thumb", "index", "middle", "ring", "pinky")
_SEP = r"(^|[_.:\-])"
THUMB_RE = re.compile(rf"(thumb|{_SEP}th([_.:\-]|\d|$|distal|middle|proximal|base|tip))", re.IGNORECASE)
FINGER_RE = {
    "thumb": THUMB_RE,
    "index": re.compile(rf"(index|{_SEP}ff)", re.IGNORECASE),
    "middle": re.compile(rf"(middle|{_SEP}mf)", re.IGNORECASE),
    "ring": re.compile(rf"(ring|{_SEP}rf)", re.IGNORECASE),
    "pinky": re.compile(rf"(pinky|little|{_SEP}lf)", re.IGNORECASE),
}


@dataclass(frozen=True)
class TipPoint:
    """A fingertip point: ``xyz`` [m] in the spec frame ``frame``; ``how`` says where it came from (README evidence, with
    model names), ``kind`` the same without names (a spec.toml comment: no model text there)."""

    frame: str
    xyz: NDArray[np.float64]
    how: str
    kind: str = ""


@dataclass(frozen=True)
class HandScan:
    """What the hand template needs of a hand model.

    Attributes:
        robot_name: the model's name; palm: the palm link (spec ``palm_frame``); tree: the whole tree at q = 0.
        joints: the actuated joints below the palm (file order); locked: those above it (held at 0).
        mimic: (joint, driver, multiplier, offset) per URDF ``<mimic>`` / MJCF joint equality.
        tips: finger name -> fingertip (leaf) link, in FINGERS order; points: finger -> its :class:`TipPoint`.
        detected: whether ``tips`` was detected; named_by: how the fingers were assigned (README evidence).
    """

    robot_name: str
    palm: str
    joints: tuple[TreeJoint, ...]
    mimic: tuple[tuple[str, str, float, float], ...]
    tips: dict[str, str]
    detected: bool
    points: dict[str, TipPoint]
    locked: tuple[str, ...]
    tree: HandTree
    named_by: str

    def chain(self, finger: str) -> list[TreeJoint]:
        """The actuated joints below the palm that move ``finger``'s tip, palm first."""
        below = {j.name for j in self.joints}
        return [j for j in self.tree.chain(self.tips[finger]) if j.name in below]


def _leaves(tree: HandTree) -> list[str]:
    groups: dict[str, tuple[int, str]] = {}
    parents = {tree.parent[lk] for lk in tree.links}
    for lk in tree.links:
        if lk in parents:
            continue
        chain = tree.chain(lk)
        if not chain:
            continue
        depth = len(tree.path(lk))
        last = chain[-1].name
        if last not in groups or depth > groups[last][0]:
            groups[last] = (depth, lk)
    keep = {g[1] for g in groups.values()}
    return [lk for lk in tree.links if lk in keep]


def _by_name(leaves: list[str]) -> dict[str, str] | None:
    """finger -> leaf when every leaf names exactly one finger and no finger twice (else None)."""
    out: dict[str, str] = {}
    for lk in leaves:
        hits = [f for f, rx in FINGER_RE.items() if rx.search(lk)]
        if len(hits) != 1 or hits[0] in out:
            return None
        out[hits[0]] = lk
    return out if "thumb" in out else None


def _base(tree: HandTree, leaf: str) -> NDArray[np.float64]:
    chain = tree.chain(leaf)
    return chain[0].anchor if chain else tree.pose[leaf][:3, 3]


def _detect(tree: HandTree, leaves: list[str], path: Path) -> tuple[dict[str, str], str]:
    if not leaves:  # found by the fuzz corpus: an IndexError before
        raise FileFormatError(path, "no leaf link below an actuated joint: no fingertip to detect (not a hand?)")
    if len(leaves) > len(FINGERS):
        raise ValidationError(
            "rwsdk new embodiment --fingertips", f"at most {len(FINGERS)} fingertip links ({path.name} has leaves {leaves})",
            "automatic detection",
        )  # fmt: skip
    named = _by_name(leaves)
    if named is not None:
        return {f: named[f] for f in FINGERS if f in named}, "link names"
    thumbs = [lk for lk in leaves if "thumb" in lk.lower()] or [lk for lk in leaves if THUMB_RE.search(lk)]
    thumb = thumbs[0] if len(thumbs) == 1 else leaves[-1]
    rest = [lk for lk in leaves if lk != thumb]
    how = "the thumb by name" if len(thumbs) == 1 else "the thumb as the last finger in file order"
    if len(rest) >= 2:
        bases = np.array([_base(tree, lk) for lk in rest])
        c = bases.mean(axis=0)
        d = np.linalg.svd(bases - c)[2][0]
        thumb_at = float((np.mean([_base(tree, thumb), tree.pose[thumb][:3, 3]], axis=0) - c) @ d)
        proj = (bases - c) @ d * (1.0 if thumb_at >= 0 else -1.0)
        rest = [rest[i] for i in np.argsort(-proj, kind="stable")]
        how += ", the others along the line across their bases from the thumb's end"
    return {"thumb": thumb, **dict(zip(FINGERS[1:], rest, strict=False))}, how


def _palm(tree: HandTree, tips: list[str], path: Path) -> str:
    """The deepest link on the path to every fingertip (one finger: the link its first joint hangs from)."""
    paths = [tree.path(lk) for lk in tips]
    common = paths[0]
    for p in paths[1:]:
        n = 0
        while n < min(len(common), len(p)) and common[n] == p[n]:
            n += 1
        common = common[:n]
    if len(tips) == 1 or (common and common[-1] in tips):
        chain = tree.chain(tips[0])
        common = tree.path(chain[0].parent) if chain else common
    if not common:
        raise FileFormatError(path, "the fingers hang from different roots: no common palm link")
    palm = common[-1]
    while re.fullmatch(r"body\d+", palm) and tree.format == "mjcf" and tree.parent[palm] and not tree.moved_by(palm):
        palm = tree.parent[palm] or palm  # an unnamed grouping body: the nearest named body it is rigid with
    return palm


def tip_point(tree: HandTree, leaf: str) -> TipPoint:
    """The fingertip point of the finger ending in ``leaf`` (module docstring: site, tip link, farthest vertex)."""
    moving = tree.moving_link(leaf)
    group = tree.rigid_with(moving)
    for name, (body, xyz) in tree.sites.items():
        if "tip" in name.lower() and body in group:
            return TipPoint(
                moving, tree.in_link(body, xyz[None], moving)[0], f"the model's site `{name}`", "the model's tip site"
            )
    if leaf != moving:
        if tree.format == "urdf":
            return TipPoint(leaf, np.zeros(3), "the tip link's origin", "the tip link's origin")
        return TipPoint(moving, tree.in_link(leaf, np.zeros((1, 3)), moving)[0], f"the origin of tip body `{leaf}`", "a tip body")
    pts = np.vstack([tree.in_link(lk, tree.geometry(lk), moving) for lk in group])
    if not len(pts):
        return TipPoint(moving, np.zeros(3), "the distal link's origin (it has no geometry)", "no geometry: the link origin")
    joint = tree.moved_by(moving)[-1]
    anchor = (np.linalg.inv(tree.pose[moving]) @ np.append(joint.anchor, 1.0))[:3]  # anchors are in the pose frame
    far = pts[np.argmax(np.linalg.norm(pts - anchor, axis=1))]
    how = f"the vertex of `{moving}`'s geometry farthest from joint `{joint.name}`"
    return TipPoint(moving, far, how, "the distal geometry's vertex farthest from its joint")


def scan_hand(tree: HandTree, path: Path, fingertips: list[str] | None = None) -> HandScan:
    """The palm, actuated joints, mimic joints and fingertips of the hand model ``tree``.

    Args:
        fingertips: fingertip links in the order thumb, index, middle, ring, pinky (None: detect them).

    Raises:
        FileFormatError: no actuated joint, no leaf, a revolute joint without limits, fingers without a common palm.
        ValidationError: a fingertip that is not a link, or more than five fingertips.
    """
    bad = [f"{j.name} ({j.type})" for j in tree.joints if j.type != "revolute"]
    bad += [f"{j.name} (revolute without limits)" for j in tree.joints if j.lower is None or j.upper is None]
    if bad:
        raise FileFormatError(path, f"the generic hand drives revolute joints with limits only; unsupported joints: {bad}")
    if not tree.joints:
        raise FileFormatError(path, "no actuated joint: not a hand")
    leaves = _leaves(tree)
    if fingertips is None:
        tips, named_by = _detect(tree, leaves, path)
        detected = True
    else:
        unknown = [f for f in fingertips if f not in tree.links]
        if unknown or not 1 <= len(fingertips) <= len(FINGERS) or len(set(fingertips)) != len(fingertips):
            raise ValidationError(
                "rwsdk new embodiment --fingertips",
                f"1-5 distinct links of {path.name} in the order {', '.join(FINGERS)} (detected leaves: {leaves})",
                repr(fingertips),
            )
        tips, detected, named_by = dict(zip(FINGERS, fingertips, strict=False)), False, "--fingertips"
    palm = _palm(tree, list(tips.values()), path)
    above = {j.name for j in tree.chain(palm)}
    joints = tuple(j for j in tree.joints if j.name not in above)
    points = {f: tip_point(tree, lk) for f, lk in tips.items()}
    return HandScan(tree.robot_name, palm, joints, tree.mimic, tips, detected, points, tuple(sorted(above)), tree, named_by)
