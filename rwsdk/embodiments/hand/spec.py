"""The declarative hand spec (``robots/<id>/spec.toml``) and its validation.

A hand directory holds ``spec.toml``, ``README.md`` and ``LICENSE``; the model file stays in the wheel
that ships it. One directory serves both sides: the common keys sit at the top, and each side
(``[right]`` / ``[left]``) gives its model file, palm frame, wrist placement, keypoint-to-robot point
mapping and mimic joints. Left/right variants are data, never code.

Every problem raises :class:`rwsdk.errors.FileFormatError` naming the spec file and the key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import HAND_SIDES
from rwsdk.embodiments.hand.sim import HandSimSettings, parse_hand_sim
from rwsdk.embodiments.model_source import ModelSource, parse_model_source
from rwsdk.embodiments.robot_dir import RobotHeader
from rwsdk.embodiments.toml_table import Table, req, req_floats, req_strs
from rwsdk.errors import FileFormatError

HUMAN_FINGERS = ("thumb", "index", "middle", "ring", "pinky")
FINGER_KEYPOINTS = {
    "thumb": (1, 2, 3, 4),
    "index": (5, 6, 7, 8),
    "middle": (9, 10, 11, 12),
    "ring": (13, 14, 15, 16),
    "pinky": (17, 18, 19, 20),
}
RETARGET_KEYS = ("temporal_weight", "posture_weight", "intermediate_weight", "penetration_weight")


@dataclass(frozen=True)
class PointSpec:
    """A robot point matched to one human keypoint: ``xyz`` [m] in the frame ``frame``; ``radius`` [m] of its collision sphere."""

    finger: str
    keypoint: int
    frame: str
    xyz: NDArray[np.float64]
    radius: float

    @property
    def is_tip(self) -> bool:
        return self.keypoint == FINGER_KEYPOINTS[self.finger][-1]


@dataclass(frozen=True)
class Mimic:
    """``q[joint] = multiplier * q[driver] + offset`` (exact, the joint is no trajectory column)."""

    joint: str
    driver: str
    multiplier: float
    offset: float


@dataclass(frozen=True)
class SideSpec:
    """One side of a hand: model, palm frame, wrist placement ``T_palm_wrist`` (4, 4), points, mimic joints.

    ``locked``: model joints held at a value [rad] (e.g. a wrist the arm provides); ``assemble``: how to
    build one MJCF file from a fragment (see :mod:`rwsdk.embodiments.hand.mjcf_assemble`).
    """

    side: str
    model: ModelSource
    palm_frame: str
    wrist: NDArray[np.float64]
    points: tuple[PointSpec, ...]
    mimic: tuple[Mimic, ...]
    locked: dict[str, float] = field(default_factory=dict)
    assemble: dict[str, Any] | None = None

    @property
    def tips(self) -> tuple[PointSpec, ...]:
        return tuple(p for p in self.points if p.is_tip)


@dataclass(frozen=True)
class HandSpec:
    """A hand as declared in its ``spec.toml`` (both sides)."""

    directory: Path
    id: str
    name: str
    maker: str
    licence: str
    tags: tuple[str, ...]
    fingers: tuple[str, ...]
    scaling: float
    retarget: dict[str, float]
    sides: dict[str, SideSpec]
    kind: str = "hand"
    sim: HandSimSettings = field(default_factory=HandSimSettings)  # [sim] (rwsdk.embodiments.hand.sim)

    @property
    def spec_path(self) -> Path:
        return self.directory / "spec.toml"


def _rotation(t: Table, key: str) -> NDArray[np.float64]:
    rows = req(t, key, list)
    try:
        R = np.array(rows, dtype=float)
    except (TypeError, ValueError):
        raise FileFormatError(t.path, f"{t.key(key)} must be a 3x3 array of numbers") from None
    if R.shape != (3, 3) or not np.isfinite(R).all() or not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
        raise FileFormatError(t.path, f"{t.key(key)} must be a proper 3x3 rotation matrix, got {rows!r}")
    return R


def _points(t: Table, fingers: tuple[str, ...]) -> tuple[PointSpec, ...]:
    raw = t.data.get("points")
    if not isinstance(raw, list) or not raw:
        raise FileFormatError(t.path, f"[[{t.section}.points]] must list at least one point per finger")
    out = []
    for i, item in enumerate(raw):
        pt = Table(item, t.path, f"{t.section}.points[{i}]") if isinstance(item, dict) else None
        if pt is None:
            raise FileFormatError(t.path, f"[{t.section}].points[{i}] must be a table")
        finger = req(pt, "finger", str)
        if finger not in fingers:
            raise FileFormatError(t.path, f"{pt.key('finger')} must be one of the hand's fingers {list(fingers)}, got {finger!r}")
        kp = req(pt, "keypoint", int)
        if kp not in FINGER_KEYPOINTS[finger]:
            raise FileFormatError(
                t.path, f"{pt.key('keypoint')} must be a {finger} keypoint {FINGER_KEYPOINTS[finger]}, got {kp}"
            )
        xyz = np.array(req_floats(pt, "xyz", 3)) if "xyz" in pt.data else np.zeros(3)
        radius = req(pt, "radius", float)
        if radius <= 0:
            raise FileFormatError(t.path, f"{pt.key('radius')} must be > 0, got {radius}")
        out.append(PointSpec(finger, kp, req(pt, "frame", str), xyz, radius))
    keys = [(p.finger, p.keypoint) for p in out]
    if len(set(keys)) != len(keys):
        raise FileFormatError(t.path, f"[[{t.section}.points]] maps a human keypoint twice: {keys}")
    missing = [f for f in fingers if not any(p.finger == f and p.is_tip for p in out)]
    if missing:
        raise FileFormatError(t.path, f"[[{t.section}.points]] has no fingertip point for finger(s) {missing}")
    return tuple(out)


def _mimic(t: Table) -> tuple[Mimic, ...]:
    out = []
    for i, item in enumerate(t.data.get("mimic", [])):
        if not isinstance(item, dict):
            raise FileFormatError(t.path, f"[{t.section}].mimic[{i}] must be a table")
        mt = Table(item, t.path, f"{t.section}.mimic[{i}]")
        off = req(mt, "offset", float) if "offset" in mt.data else 0.0
        out.append(Mimic(req(mt, "joint", str), req(mt, "driver", str), req(mt, "multiplier", float), off))
    if len({m.joint for m in out}) != len(out) or {m.joint for m in out} & {m.driver for m in out}:
        raise FileFormatError(t.path, f"[{t.section}].mimic: a joint is mimicked twice or a driver is itself a mimic joint")
    return tuple(out)


def _side(top: Table, side: str, fingers: tuple[str, ...]) -> SideSpec:
    t = top.sub(side)
    T = np.eye(4)
    T[:3, :3] = _rotation(t, "wrist_rotation")
    T[:3, 3] = req_floats(t, "wrist_xyz", 3)
    locked = t.data.get("locked", {})
    if not isinstance(locked, dict) or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in locked.values()):
        raise FileFormatError(t.path, f"[{side}].locked must be a table of joint name -> value [rad], got {locked!r}")
    asm = t.data.get("assemble")
    if asm is not None and not (isinstance(asm, dict) and set(asm) <= {"compiler", "top", "asset"}):
        raise FileFormatError(t.path, f"[{side}.assemble] takes compiler, top and asset only, got {asm!r}")
    model = parse_model_source(t.sub("model"))
    if asm is not None and model.format != "mjcf":
        raise FileFormatError(t.path, f"[{side}.assemble] applies to MJCF models only")
    pts = _points(t, fingers)
    return SideSpec(side, model, req(t, "palm_frame", str), T, pts, _mimic(t), {k: float(v) for k, v in locked.items()}, asm)


def from_tables(top: Table, header: RobotHeader) -> HandSpec:
    """The hand tables of a spec whose shared keys are ``header`` (called by :func:`rwsdk.embodiments.spec.load_spec`).

    Raises:
        FileFormatError: a required key is missing, or a value has the wrong type/shape.
    """
    path = top.path
    fingers = tuple(req_strs(top, "fingers"))
    if not set(fingers) <= set(HUMAN_FINGERS) or len(set(fingers)) != len(fingers) or "thumb" not in fingers:
        raise FileFormatError(
            path, f"fingers must be distinct human fingers {HUMAN_FINGERS} including the thumb, got {list(fingers)}"
        )
    sides = tuple(req_strs(top, "sides"))
    if not set(sides) <= set(HAND_SIDES):
        raise FileFormatError(path, f"sides must be among {HAND_SIDES}, got {list(sides)}")
    scaling = req(top, "scaling", float)
    if not scaling > 0:
        raise FileFormatError(path, f"scaling must be > 0, got {scaling}")
    rt = top.sub("retarget")
    weights = {}
    for key in RETARGET_KEYS:
        w = req(rt, key, float)
        if not (math.isfinite(w) and w >= 0):
            raise FileFormatError(path, f"[retarget].{key} must be a finite number >= 0, got {w!r}")
        weights[key] = w
    return HandSpec(
        **header.fields(),
        fingers=fingers,
        scaling=scaling,
        retarget=weights,
        sides={s: _side(top, s, fingers) for s in sides},
        sim=parse_hand_sim(top),
    )
