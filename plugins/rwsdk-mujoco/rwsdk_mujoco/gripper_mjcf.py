"""Compose a real gripper model into the scene for arms whose model file has no fingers.

An arm's ``[gripper]`` spec names, as the first word of its ``source``, the MJCF file of the gripper
(e.g. ``robosuite/models/assets/grippers/rethink_gripper.xml``), a path relative to an install root on
``sys.path``. The file is read as a file (the wheel that ships it is never imported); its actuators,
sensors, tendons and equalities are dropped and its root body is attached to the ``ee_frame`` body at
the identity pose (the frame robosuite mounts its grippers on; the spec's TCP offset is the gripper's
grasp centre). Every finger joint then gets its own position servo: driven joints follow the trajectory,
mimic joints ``multiplier * q_driver + offset`` (the spec's ``mimic`` rule).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from rwsdk.errors import FileFormatError

PREFIX = "gripper_"


def gripper_file(gripper: Any) -> Path | None:
    """The gripper MJCF named by ``gripper.source`` (first word, ``.xml``), or None when it names none."""
    word = str(getattr(gripper, "source", "")).split(" ", 1)[0]
    if not word.endswith(".xml"):
        return None
    for root in sys.path:
        if root and (Path(root) / word).is_file():
            return Path(root) / word
    return None


def _clean_xml(path: Path) -> str:
    """The gripper file's XML with asset paths made absolute and repeated asset names dropped (first kept).

    robosuite's ``robotiq_gripper_85.xml`` declares one mesh name twice and ``xarm7_gripper.xml`` puts a
    ``group`` attribute on ``<default>`` (robosuite's own loader tolerates both; MuJoCo does not).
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


def attach_gripper(spec: Any, ee_frame: str, gripper: Any, linkage: bool = False) -> Path | None:
    """Attach the gripper of ``gripper`` (a GripperSpec) to body ``ee_frame`` of ``spec``; the file attached.

    Joint names keep the file's names (the spec's joint names); other element names get the prefix
    ``gripper_``. Only grippers whose joints are all slide joints are attached unless ``linkage`` is True:
    linkage grippers (Robotiq 2F-85, xArm Gripper) rely on the file's tendon / equality couplings, which
    per-joint mimic servos do not reproduce well enough to hold an object (tried: the Robotiq 2F-85 pushed
    the box away on every trial), so for them None is returned and the arm replays in the explicit weld mode.

    Raises:
        FileFormatError: the gripper file cannot be loaded or lacks a joint the spec names.
    """
    import mujoco

    path = gripper_file(gripper)
    if path is None:
        raise FileFormatError(str(getattr(gripper, "source", "")), "[gripper].source names no installed gripper MJCF file")
    try:
        child = mujoco.MjSpec.from_string(_clean_xml(path))
    except (ValueError, mujoco.FatalError) as exc:
        raise FileFormatError(path, f"MuJoCo cannot load the gripper model: {exc}") from None
    for kind in ("actuators", "sensors", "keys", "tendons", "equalities"):
        for el in list(getattr(child, kind)):
            child.delete(el)
    names = {j.name: j for j in child.joints}
    if not linkage and any(j.type != mujoco.mjtJoint.mjJNT_SLIDE for j in names.values()):
        return None
    wanted = (*gripper.joints, *(m.joint for m in gripper.mimic))
    missing = [n for n in wanted if n not in names]
    if missing:
        raise FileFormatError(path, f"gripper joints {missing} named by the spec are not in the file (it has {sorted(names)})")
    spec.body(ee_frame).add_frame().attach_body(child.worldbody.first_body(), PREFIX, "")
    for j in spec.joints:  # the trajectory's columns use the file's joint names
        if j.name.startswith(PREFIX) and j.name[len(PREFIX) :] in names:
            j.name = j.name[len(PREFIX) :]
    return path
