"""Template values of ``rwsdk new embodiment NAME --kind hand``: the hand spec of one side of a hand."""

from __future__ import annotations

from rwsdk.templates.hand_scan import HandScan
from rwsdk.templates.toml_text import literal

TIP_RADIUS = 0.01  # [m] collision sphere of a fingertip point (a 20 mm wide finger); edit per robot
KEYPOINT = {"thumb": 4, "index": 8, "middle": 12, "ring": 16, "pinky": 20}


def _q(s: str) -> str:
    return literal(s, "URDF name")


def side_tables(scan: HandScan, side: str, values: dict[str, str]) -> str:
    """The ``[<side>]``, ``[<side>.model]``, ``[[<side>.points]]`` and ``[[<side>.mimic]]`` tables (TOML text)."""
    how = "detected from the URDF's leaf links" if scan.detected else "given with --fingertips"
    lines = [
        f"[{side}]",
        f"palm_frame = {_q(scan.palm)}   # the URDF's root link",
        "wrist_xyz = [0.0, 0.0, 0.0]     # the human wrist keypoint in palm_frame [m]: set it to the mounting face",
        "wrist_rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]  # MANO wrist axes in palm_frame",
        "",
        f"[{side}.model]  # no `wheel`: the model ships in this robot directory (paths relative to it)",
        f"path = {_q(values['model_path'])}",
        'format = "urdf"',
        'package_dirs = ["model"]',
        f"upstream = {_q(values['upstream'])}",
        f"licence = {_q(values['model_licence'])}",
        "",
        f"# fingertips {how}: check the finger each link drives",
    ]
    for finger, link in scan.tips.items():
        lines += [f"[[{side}.points]]", f'finger = "{finger}"', f"keypoint = {KEYPOINT[finger]}", f"frame = {_q(link)}"]
        lines += [f"radius = {TIP_RADIUS}"]
    for joint, driver, mult, off in scan.mimic:
        lines += [f"[[{side}.mimic]]", f"joint = {_q(joint)}", f"driver = {_q(driver)}", f"multiplier = {mult!r}"]
        lines += [f"offset = {off!r}"]
    return "\n".join(lines) + "\n"


def hand_values(scan: HandScan, side: str, values: dict[str, str]) -> dict[str, str]:
    """Template values added for the hand files (``values`` holds the common ones: name, dist, package, ...)."""
    values = dict(values)
    values["model_path"] = f"model/{values['urdf_name']}"
    values["entry_point"] = f'{values["name"]}-{side} = "{values["package"]}:{values["name"]}_{side}"'
    values["entry_name"], values["entry_target"] = f"{values['name']}-{side}", f"{values['package']}:{values['name']}_{side}"
    values["embodiment_name"] = f"{values['name']}-{side}"
    fingers = list(scan.tips)
    mimic_joints = {m[0] for m in scan.mimic}
    independent = [j.name for j in scan.joints if j.name not in mimic_joints]
    values.update(
        side=side,
        fingers=literal(fingers, "fingers")[1:-1],
        finger_list=", ".join(f"{f} `{lk}`" for f, lk in scan.tips.items()),
        n_fingers=str(len(fingers)),
        dof=str(len(independent)),
        joint_list=", ".join(f"`{j}`" for j in independent),
        mimic_list=", ".join(f"`{m[0]}` = {m[2]:g} * `{m[1]}` + {m[3]:g}" for m in scan.mimic) or "none",
        palm=scan.palm,
        tip_how="detected from the URDF's leaf links" if scan.detected else "given with `--fingertips`",
        side_tables=side_tables(scan, side, values),
    )
    return values
