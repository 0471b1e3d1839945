"""Template values of ``rwsdk new embodiment NAME --kind humanoid``: an rwsdk-humanoids spec from a URDF scan."""

from __future__ import annotations

import numpy as np

from rwsdk.embodiments.robot_dir import PLACEHOLDER
from rwsdk.templates.humanoid_scan import HumanoidScan
from rwsdk.templates.toml_text import literal

PARENTS = {
    "pelvis": None, "left_hip": "pelvis", "left_knee": "left_hip", "left_ankle": "left_knee", "left_toe": "left_ankle",
    "right_hip": "pelvis", "right_knee": "right_hip", "right_ankle": "right_knee", "right_toe": "right_ankle",
    "left_shoulder": "pelvis", "left_elbow": "left_shoulder", "left_wrist": "left_elbow",
    "right_shoulder": "pelvis", "right_elbow": "right_shoulder", "right_wrist": "right_elbow",
}  # fmt: skip
"""The body map's human joints, root first, each with the joint its limb length is scaled from."""
WEIGHTS = {"pelvis": 5.0, "hip": 0.0, "knee": 2.0, "ankle": 3.0, "toe": 1.0, "shoulder": 2.0, "elbow": 2.0, "wrist": 2.0}
"""Position-task weight per human joint (the first-party G1 / H1 / Talos values; hips are scaled, not tracked)."""


def _q(s: str) -> str:
    return literal(s, "URDF name")


def _num(x: float) -> str:
    return repr(round(float(x), 4) + 0.0)


def _vec(v: np.ndarray) -> str:
    return "[" + ", ".join(_num(x) for x in v) + "]"


def placeholders(scan: HumanoidScan) -> list[str]:
    """The spec keys the scan could not fill (written as :data:`PLACEHOLDER`)."""
    out = [k for k, v in (("[kinematics].base_frame", scan.pelvis), ("[kinematics].torso_frame", scan.torso)) if v is None]
    out += [f"[feet.{s}].frame" for s, f in scan.feet.items() if f.frame is None]
    return out + [f"[body_map].{h}.link" for h, (link, _) in scan.points.items() if link is None]


def body_tables(scan: HumanoidScan) -> str:
    """The ``[kinematics]``, ``[feet.*]`` and ``[body_map]`` tables (TOML text)."""
    todo = "   # TODO: not detected from the URDF: name the link"
    lines = ["[kinematics]"]
    lines.append(f"base_frame = {_q(scan.pelvis or PLACEHOLDER)}" + (todo if scan.pelvis is None else "   # the pelvis"))
    lines.append(
        f"torso_frame = {_q(scan.torso or PLACEHOLDER)}" + (todo if scan.torso is None else "   # the arms hang from it")
    )
    lines += [
        "# the neutral pose (every joint 0, clipped to its limits); set a standing posture if it is not one",
        "home = {}",
        "",
    ]
    for side, foot in scan.feet.items():
        lines.append(f"# {side} foot: x forward, z up at the neutral pose; sole corners [m]: {foot.how}")
        lines.append(f"[feet.{side}]")
        lines.append(f"frame = {_q(foot.frame or PLACEHOLDER)}" + (todo if foot.frame is None else ""))
        lines.append("corners = [" + ", ".join(_vec(c) for c in foot.corners) + "]")
    lines += ["", "[body_map]   # human joint -> robot link (+ offset [m] in it); parent: the limb length it scales from"]
    for human, parent in PARENTS.items():
        link, offset = scan.points[human]
        fields = [f"link = {_q(link or PLACEHOLDER)}"]
        fields += [f"offset = {_vec(offset)}"] if np.any(offset) else []
        fields += [f"parent = {_q(parent)}"] if parent else []
        fields.append(f"weight = {WEIGHTS[human.split('_')[-1]]}")
        lines.append(f"{human} = {{ {', '.join(fields)} }}" + (todo if link is None else ""))
    return "\n".join(lines) + "\n"


def humanoid_values(scan: HumanoidScan, values: dict[str, str]) -> dict[str, str]:
    """Template values added for the humanoid files (``values`` holds the common ones: name, dist, package, ...)."""
    values = dict(values)
    todo = placeholders(scan)
    values.update(
        dof=str(len(scan.joints)),
        joint_list=", ".join(f"`{j.name}`" for j in scan.joints),
        model_dir="model",
        body_tables=body_tables(scan),
        scan_notes="\n".join(f"  - {n}" for n in scan.notes),
        body_list=", ".join(f"{h} `{lk}`" for h, (lk, _) in scan.points.items() if lk is not None),
        feet_list="; ".join(f"{s} `{f.frame or PLACEHOLDER}` ({f.how})" for s, f in scan.feet.items()),
        todo_list=", ".join(f"`{k}`" for k in todo) or "none",
    )
    return values
