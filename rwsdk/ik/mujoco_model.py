"""A kinematics-only MuJoCo model of a RobotModel, for the mink backend.

MJCF sources are compiled as they are. URDF sources go through MuJoCo's URDF importer after removing
visual and collision elements (mesh URIs are not needed for IK and ``package://`` does not resolve in
MuJoCo) and adding ``<mujoco><compiler fusestatic="false" .../></mujoco>`` so that every link, including
fixed ones such as a TCP link, stays a body. Bodies without inertia get a tiny bound mass (only the
kinematics are used).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from typing import TYPE_CHECKING, Any

from rwsdk.errors import BackendUnavailableError

if TYPE_CHECKING:
    from rwsdk.kinematics.model import RobotModel


def urdf_for_mujoco(urdf_xml: str) -> str:
    """URDF text without visual / collision elements and with a MuJoCo compiler extension."""
    from rwsdk.kinematics.loading import strip_geometry

    root = ET.fromstring(strip_geometry(urdf_xml))
    for el in root.findall("mujoco"):
        root.remove(el)
    ext = ET.SubElement(root, "mujoco")
    ET.SubElement(ext, "compiler", {"fusestatic": "false", "discardvisual": "true", "boundmass": "1e-6", "boundinertia": "1e-9"})
    return ET.tostring(root, encoding="unicode")


def build_mujoco_model(model: RobotModel) -> Any:
    """``mujoco.MjModel`` with the same kinematic tree as ``model``'s source file.

    Raises:
        BackendUnavailableError: MuJoCo cannot compile the file (the message carries MuJoCo's reason).
    """
    import mujoco

    try:
        if model.source_format == "mjcf":
            return mujoco.MjModel.from_xml_path(model.source_path)
        return mujoco.MjModel.from_xml_string(urdf_for_mujoco(model.urdf_xml or ""))
    except ValueError as exc:
        raise BackendUnavailableError("mink", f"MuJoCo cannot compile {model.source_path}: {exc}") from exc


def frame_of(mj_model: Any, name: str) -> tuple[str, int]:
    """(``"body"`` or ``"site"``, id) of a MuJoCo body or site called ``name``."""
    import mujoco

    for kind, obj in (("body", mujoco.mjtObj.mjOBJ_BODY), ("site", mujoco.mjtObj.mjOBJ_SITE)):
        i = mujoco.mj_name2id(mj_model, obj, name)
        if i >= 0:
            return kind, i
    raise BackendUnavailableError("mink", f"the MuJoCo model has no body or site named {name!r}")
