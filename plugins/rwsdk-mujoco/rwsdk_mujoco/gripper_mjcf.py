"""Compose a real gripper model into the scene for arms whose model file has no fingers.

An arm's ``[gripper]`` spec names, as the first word of its ``source``, the MJCF file of the gripper
(e.g. ``robosuite/models/assets/grippers/rethink_gripper.xml``), a path relative to an install root on
``sys.path``. The file is read as a file (the wheel that ships it is never imported); its actuators,
sensors, tendons and equalities are dropped and its root body is attached to the ``ee_frame`` body at
the identity pose (the frame robosuite mounts its grippers on; the spec's TCP offset is the gripper's
grasp centre). Slide-joint fingers then get a position servo each (driven joints follow the trajectory,
mimic joints ``multiplier * q_driver + offset``, the spec's ``mimic`` rule, on the targets); the linkage of a
hinge-joint gripper is closed by joint equalities on the actual angles instead, with a servo on the driver only.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from rwsdk.embodiments.model_cache import fetched_roots
from rwsdk.errors import FileFormatError

PREFIX = "gripper_"
LINKAGE_SOLREF = 0.005  # [s] time constant of the linkage joint equalities (stiff, critically damped)
FINGER_SOLREF = 0.004  # [s] time constant of finger contacts (critically damped)
FINGER_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)  # impedance 0.95 -> 0.99 over 1 mm of penetration


def gripper_file(gripper: Any) -> Path | None:
    """The gripper MJCF named by ``gripper.source`` (first word, ``.xml``), or None when it names none.

    The path is looked up under every ``sys.path`` entry, then under the wheels ``rwsdk models fetch`` unpacked.
    """
    word = str(getattr(gripper, "source", "")).split(" ", 1)[0]
    if not word.endswith(".xml"):
        return None
    for root in [*sys.path, *map(str, fetched_roots())]:
        if root and (Path(root) / word).is_file():
            return Path(root) / word
    return None


def _clean_xml(path: Path) -> str:
    """The gripper file's XML with asset paths made absolute and repeated asset names dropped (first kept).

    robosuite's ``robotiq_gripper_85.xml`` declares one mesh name twice and ``xarm7_gripper.xml`` puts a
    ``group`` attribute on ``<default>`` (robosuite's own loader tolerates both; MuJoCo does not). Its files
    have no ``<compiler angle>``: their joint ranges are radians (robosuite's world sets ``angle="radian"``),
    not MuJoCo's default degrees, which would shrink the Robotiq's 0..0.8 rad finger range to 0..0.014 rad.
    """
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise FileFormatError(path, f"not valid XML: {exc}") from None
    for el in root.iter("default"):
        el.attrib.pop("group", None)
    for asset in root.iter("asset"):
        seen: set[tuple[str, str]] = set()
        for el in list(asset):
            key = (el.tag, el.get("name", ""))
            if key[1] and key in seen:
                asset.remove(el)
                continue
            seen.add(key)
            if el.get("file"):
                el.set("file", str((path.parent / el.get("file", "")).resolve()))
    return ET.tostring(root, encoding="unicode")


def attach_gripper(spec: Any, ee_frame: str, gripper: Any) -> Path | None:
    """Attach the gripper of ``gripper`` (a GripperSpec) to body ``ee_frame`` of ``spec``; the file attached.

    Joint names keep the file's names (the spec's joint names); other element names get the prefix
    ``gripper_``. A gripper whose joints are all slide joints keeps a servo per joint (mimic joints follow
    the driver's target). A linkage gripper (hinge joints: Robotiq 2F-85, xArm Gripper) is made a rigid
    linkage: each mimic joint is tied to its driver's *actual* angle by a joint equality
    ``q = multiplier * q_driver + offset`` (the file's own tendons / connect constraints are dropped), so only
    the driven joints get servos (:func:`linkage_followers` names the tied joints).

    Raises:
        FileFormatError: the gripper file cannot be loaded or lacks a joint the spec names.
    """
    import mujoco

    path = gripper_file(gripper)
    if path is None:
        raise FileFormatError(str(getattr(gripper, "source", "")), "[gripper].source names no installed gripper MJCF file")
    text = _clean_xml(path)
    try:
        child = mujoco.MjSpec.from_string(text)
    except (ValueError, mujoco.FatalError) as exc:
        raise FileFormatError(path, f"MuJoCo cannot load the gripper model: {exc}") from None
    if "angle=" not in text:  # no <compiler angle>: robosuite's files are in radians (its world says so)
        child.compiler.degree = False
    for kind in ("actuators", "sensors", "keys", "tendons", "equalities"):
        for el in list(getattr(child, kind)):
            child.delete(el)
    names = {j.name: j for j in child.joints}
    wanted = (*gripper.joints, *(m.joint for m in gripper.mimic))
    missing = [n for n in wanted if n not in names]
    if missing:
        raise FileFormatError(path, f"gripper joints {missing} named by the spec are not in the file (it has {sorted(names)})")
    spec.body(ee_frame).add_frame().attach_body(child.worldbody.first_body(), PREFIX, "")
    for j in spec.joints:  # the trajectory's columns use the file's joint names
        if j.name.startswith(PREFIX) and j.name[len(PREFIX) :] in names:
            j.name = j.name[len(PREFIX) :]
            j.frictionloss = 0.0  # as for the arm's joints (robot_mjcf): xarm7_gripper.xml's 1 N m per joint
            # would stall the linkage (6 joints tied to one driver servo)
    for g in spec.geoms:  # stiff, critically damped finger contacts (robotiq_gripper_85.xml's solref 0.01 s with
        if g.name.startswith(PREFIX):  # damping ratio 0.25 let the box bounce and creep out of the pads)
            g.solref, g.solimp = [FINGER_SOLREF, 1.0], list(FINGER_SOLIMP)
    for m in linkage_mimics(spec, gripper):
        eq = spec.add_equality(name=f"linkage_{m.joint}", type=mujoco.mjtEq.mjEQ_JOINT)
        eq.name1, eq.name2 = m.joint, m.driver
        eq.data[:5] = [m.offset, m.multiplier, 0.0, 0.0, 0.0]
        eq.solref = [LINKAGE_SOLREF, 1.0]
    return path


def linkage_mimics(spec: Any, gripper: Any) -> tuple[Any, ...]:
    """The mimic rules of ``gripper`` that are tied by joint equalities: all of them when any finger joint of the
    gripper in ``spec`` (MjSpec, after :func:`attach_gripper`) is a hinge, none for slide-joint grippers."""
    import mujoco

    finger = {*gripper.joints, *(m.joint for m in gripper.mimic)}
    hinge = any(j.name in finger and j.type == mujoco.mjtJoint.mjJNT_HINGE for j in spec.joints)
    return tuple(gripper.mimic) if hinge else ()
