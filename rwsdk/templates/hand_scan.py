"""Reading a dexterous-hand URDF for the hand template: palm, fingertip links, finger assignment, mimic joints.

Fingertips are the URDF's leaf links below at least one actuated joint, one per finger (leaves hanging from
the same last actuated joint count once: the deepest is kept). The thumb is the leaf whose name contains
``thumb`` (else ``th``-prefixed link names, else the last finger in file order, as in the Allegro and Shadow
URDFs); the other leaves take index, middle, ring, pinky in file order. ``fingertips`` overrides the detection.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from rwsdk.errors import FileFormatError, ValidationError
from rwsdk.templates.urdf_scan import ACTUATED, Joint, joints_of

FINGERS = ("thumb", "index", "middle", "ring", "pinky")
THUMB_RE = re.compile(r"(thumb|(^|[_.\-])th([_.\-]|\d|$))", re.IGNORECASE)


@dataclass(frozen=True)
class HandScan:
    """What the hand template needs of a URDF.

    Attributes:
        robot_name: the ``<robot name>``; palm: the root link (the palm frame).
        joints: the actuated joints (file order); mimic: (joint, driver, multiplier, offset) per ``<mimic>``.
        tips: finger name -> fingertip link, in FINGERS order; detected: whether ``tips`` was detected.
    """

    robot_name: str
    palm: str
    joints: tuple[Joint, ...]
    mimic: tuple[tuple[str, str, float, float], ...]
    tips: dict[str, str]
    detected: bool


def _mimics(robot: ET.Element, path: Path) -> list[tuple[str, str, float, float]]:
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
    return out


def _detect(leaves: list[str], path: Path) -> dict[str, str]:
    if not leaves:  # found by the fuzz corpus: an IndexError before
        raise FileFormatError(path, "no leaf link below an actuated joint: no fingertip to detect (not a hand?)")
    if len(leaves) > len(FINGERS):
        raise ValidationError(
            "rwsdk new embodiment --fingertips", f"at most {len(FINGERS)} fingertip links ({path.name} has leaves {leaves})",
            "automatic detection",
        )  # fmt: skip
    thumbs = [lk for lk in leaves if "thumb" in lk.lower()] or [lk for lk in leaves if THUMB_RE.search(lk)]
    thumb = thumbs[0] if len(thumbs) == 1 else leaves[-1]
    rest = [lk for lk in leaves if lk != thumb]
    return {"thumb": thumb, **dict(zip(FINGERS[1:], rest, strict=False))}


def scan_hand(robot: ET.Element, path: Path, fingertips: list[str] | None = None) -> HandScan:
    """The palm, actuated joints, mimic joints and fingertip links of the hand URDF ``robot``.

    Args:
        fingertips: fingertip links in the order thumb, index, middle, ring, pinky (None: detect them).

    Raises:
        FileFormatError: several root links, a cycle, no actuated joint, or a joint the generic hand cannot drive.
        ValidationError: a fingertip that is not a link, or more than five fingertips.
    """
    joints = joints_of(robot, path)
    links = [lk.get("name", "") for lk in robot.findall("link")]
    by_child = {j.child: j for j in joints}
    roots = [lk for lk in links if lk not in by_child]
    if len(roots) != 1:
        raise FileFormatError(path, f"expected one root link (the palm), found {roots}")
    bad = [f"{j.name} ({j.type})" for j in joints if j.type in ACTUATED and j.type != "revolute"]
    bad += [
        f"{j.name} (revolute without limits)" for j in joints if j.type == "revolute" and (j.lower is None or j.upper is None)
    ]
    bad += [f"{j.name} ({j.type})" for j in joints if j.type not in (*ACTUATED, "fixed")]
    if bad:
        raise FileFormatError(path, f"the generic hand drives revolute joints with limits only; unsupported joints: {bad}")
    actuated = tuple(j for j in joints if j.type in ACTUATED)
    if not actuated:
        raise FileFormatError(path, "no actuated joint: not a hand")

    def last_actuated(link: str) -> tuple[str | None, int]:
        depth, seen, last = 0, set(), None
        while link in by_child:
            if link in seen:
                raise FileFormatError(path, f"the joint tree has a cycle at link {link!r}")
            seen.add(link)
            j = by_child[link]
            last = last or (j.name if j.type in ACTUATED else None)
            depth += 1
            link = j.parent
        return last, depth

    parents = {j.parent for j in joints}
    groups: dict[str, tuple[int, str]] = {}
    for lk in links:
        if lk in parents:
            continue
        last, depth = last_actuated(lk)
        if last is not None and (last not in groups or depth > groups[last][0]):
            groups[last] = (depth, lk)
    leaves = [lk for lk in links if any(lk == g[1] for g in groups.values())]
    if fingertips is None:
        tips, detected = _detect(leaves, path), True
    else:
        unknown = [f for f in fingertips if f not in links]
        if unknown or not 1 <= len(fingertips) <= len(FINGERS) or len(set(fingertips)) != len(fingertips):
            raise ValidationError(
                "rwsdk new embodiment --fingertips",
                f"1-5 distinct links of {path.name} in the order {', '.join(FINGERS)} (detected leaves: {leaves})",
                repr(fingertips),
            )
        tips, detected = dict(zip(FINGERS, fingertips, strict=False)), False
    return HandScan(robot.get("name", path.stem), roots[0], actuated, tuple(_mimics(robot, path)), tips, detected)
