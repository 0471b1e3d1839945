"""Template values of ``rwsdk new embodiment NAME --kind hand``: the hand spec of one side of a hand, calibrated.

The palm frame, wrist placement and length scale come from :func:`rwsdk.templates.hand_calibrate.calibrate`; the
fingertip points from :mod:`rwsdk.templates.hand_scan`. What was measured goes into the robot README (evidence).
"""

from __future__ import annotations

import numpy as np

from rwsdk.templates.hand_calibrate import Calibration
from rwsdk.templates.hand_scan import HandScan
from rwsdk.templates.toml_text import literal

TIP_RADIUS = 0.01  # [m] collision sphere of a fingertip point (a 20 mm wide finger); edit per robot
KEYPOINT = {"thumb": 4, "index": 8, "middle": 12, "ring": 16, "pinky": 20}


def _q(s: str) -> str:
    return literal(s, "URDF name")


def _floats(v: np.ndarray, digits: int = 6) -> str:
    return literal([float(round(float(c), digits)) + 0.0 for c in v], "number")


def side_tables(scan: HandScan, cal: Calibration, side: str, values: dict[str, str]) -> str:
    """The ``[<side>]``, ``[<side>.model]``, ``[[<side>.points]]`` and ``[[<side>.mimic]]`` tables (TOML text)."""
    how = "detected from the model's leaf links" if scan.detected else "given with --fingertips"
    rows = ", ".join(literal([float(c) + 0.0 for c in r], "number") for r in cal.wrist_rotation)
    lines = [
        f"[{side}]",
        f"palm_frame = {_q(cal.palm)}   # proposed by the calibration (README.md)",
        f"wrist_xyz = {_floats(cal.wrist_xyz)}   # [m] the human wrist keypoint in palm_frame (README.md: how)",
        f"wrist_rotation = [{rows}]  # MANO wrist axes (columns) in palm_frame",
    ]
    if scan.locked:
        lines.append("locked = {" + ", ".join(f"{_q(j)} = 0.0" for j in scan.locked) + "}  # joints above the palm (a wrist)")
    fmt = values["model_format"]
    lines += [
        "",
        f"[{side}.model]  # no `wheel`: the model ships in this robot directory (paths relative to it)",
        f"path = {_q(values['model_path'])}",
        f'format = "{fmt}"',
        *(['package_dirs = ["model"]'] if fmt == "urdf" else []),
        f"upstream = {_q(values['upstream'])}",
        f"licence = {_q(values['model_licence'])}",
        "",
        f"# fingertips {how}: check the finger each link drives",
    ]
    for finger, pt in scan.points.items():
        lines += [f"[[{side}.points]]   # {pt.kind}", f'finger = "{finger}"', f"keypoint = {KEYPOINT[finger]}"]
        lines.append(f"frame = {_q(pt.frame)}")
        if np.abs(pt.xyz).max() > 0:
            lines.append(f"xyz = {_floats(pt.xyz)}")
        lines += [f"radius = {TIP_RADIUS}"]
    for joint, driver, mult, off in scan.mimic:
        lines += [f"[[{side}.mimic]]", f"joint = {_q(joint)}", f"driver = {_q(driver)}", f"multiplier = {mult!r}"]
        lines += [f"offset = {off!r}"]
    return "\n".join(lines) + "\n"


def hand_values(scan: HandScan, cal: Calibration, side: str, values: dict[str, str]) -> dict[str, str]:
    """Template values added for the hand files (``values`` holds the common ones: name, dist, package, ...)."""
    values = dict(values)
    entry, attr = f"{values['name']}-{side}", f"{values['ident']}_{side}"  # allegro-right = rwsdk_hands:allegro_right
    values["entry_point"] = f'{entry} = "{values["package"]}:{attr}"'
    values["entry_name"], values["entry_target"] = entry, f"{values['package']}:{attr}"
    values["embodiment_name"] = entry
    fingers = list(scan.tips)
    mimic_joints = {m[0] for m in scan.mimic}
    independent = [j.name for j in scan.joints if j.name not in mimic_joints]
    values.update(
        side=side,
        fingers=literal(fingers, "fingers")[1:-1],
        finger_list=", ".join(f"{f} `{lk}` ({scan.points[f].how})" for f, lk in scan.tips.items()),
        n_fingers=str(len(fingers)),
        dof=str(len(independent)),
        joint_list=", ".join(f"`{j}`" for j in independent),
        mimic_list=", ".join(f"`{m[0]}` = {m[2]:g} * `{m[1]}` + {m[3]:g}" for m in scan.mimic) or "none",
        locked_list=", ".join(f"`{j}`" for j in scan.locked) or "none",
        palm=cal.palm,
        scaling=literal(cal.scaling, "scaling"),
        tip_how=("detected from the model's leaf links" if scan.detected else "given with `--fingertips`")
        + f" (fingers named by {scan.named_by})",
        calibration="\n".join(f"  - {line}" for line in cal.evidence),
        side_tables=side_tables(scan, cal, side, values),
    )
    return values
