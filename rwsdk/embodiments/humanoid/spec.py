"""The declarative humanoid spec (``robots/<id>/spec.toml``) and its validation.

A robot directory holds ``spec.toml``, ``README.md`` and ``LICENSE``; the model file stays in the wheel
that ships it. The spec names the floating-base frame, the feet (frame + sole corners), the map from
human joints to robot points (link + offset, the parent joint for limb-length scaling, a weight) and
the IK weights, and optionally (``[hands]``) the hand embodiment whose retargeting fills each side's
finger joints (:mod:`rwsdk.embodiments.humanoid.hands`), and optionally (``[interaction]``) each hand's contact
point (a link + offset + radius: the sphere that touches a carried object) and the object scale policy
(:mod:`rwsdk.embodiments.humanoid.interaction`). Every problem raises :class:`rwsdk.errors.FileFormatError`
naming the file and the key.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import HAND_SIDES
from rwsdk.embodiments.model_source import ModelSource, check_inside, parse_model_source
from rwsdk.embodiments.robot_dir import PLACEHOLDER, RobotHeader, retarget_weights
from rwsdk.embodiments.toml_table import Table, req, req_floats
from rwsdk.errors import FileFormatError

HUMAN_JOINTS = (
    "pelvis", "left_hip", "left_knee", "left_ankle", "left_toe", "right_hip", "right_knee", "right_ankle", "right_toe",
    "left_shoulder", "left_elbow", "left_wrist", "right_shoulder", "right_elbow", "right_wrist",
)  # fmt: skip
RETARGET_KEYS = (
    "pelvis_rot_weight", "torso_rot_weight", "foot_weight", "foot_flat", "ground_weight", "posture_weight",
    "smooth_weight", "max_iters", "self_collision_weight", "damping", "contact_weight", "penetration_weight",
)  # fmt: skip
OBJECT_SCALES = ("keep", "robot")


@dataclass(frozen=True)
class BodyPoint:
    """One human joint's robot point: ``link`` frame + ``offset`` (3,) [m] in it; ``parent`` human joint."""

    human: str
    link: str
    offset: NDArray[np.float64]
    parent: str | None
    weight: float


@dataclass(frozen=True)
class HandPoint:
    """A hand's contact sphere: ``link`` frame + ``offset`` (3,) [m] in it (the palm centre) and ``radius`` [m]."""

    side: str
    link: str
    offset: NDArray[np.float64]
    radius: float


@dataclass(frozen=True)
class FootSpec:
    """A foot: its frame and the sole corners (4, 3) [m] in that frame."""

    side: str
    frame: str
    corners: NDArray[np.float64]


@dataclass(frozen=True)
class HumanoidSpec:
    """One humanoid as declared in its ``spec.toml`` (see the module docstring)."""

    directory: Path
    id: str
    name: str
    maker: str
    dof: int
    licence: str
    tags: tuple[str, ...]
    model: ModelSource
    base_frame: str
    torso_frame: str
    home: dict[str, float]
    feet: tuple[FootSpec, FootSpec]
    body_map: tuple[BodyPoint, ...]
    retarget: dict[str, float]
    joints: tuple[str, ...] = ()
    collision_srdf: str | None = None
    hands: dict[str, str] = field(default_factory=dict)
    hand_points: tuple[HandPoint, ...] = ()
    object_scale: str = "keep"
    kind: str = "humanoid"

    @property
    def spec_path(self) -> Path:
        return self.directory / "spec.toml"

    def point(self, human: str) -> BodyPoint:
        """The body point of human joint ``human``."""
        for p in self.body_map:
            if p.human == human:
                return p
        raise KeyError(human)

    def hand_point(self, side: str) -> HandPoint:
        """The ``[interaction]`` contact sphere of hand ``side``; without one, the body map's wrist point, radius 0."""
        for h in self.hand_points:
            if h.side == side:
                return h
        wrist = self.point(f"{side}_wrist")
        return HandPoint(side, wrist.link, wrist.offset, 0.0)


def _point(t: Table, human: str) -> BodyPoint:
    if human not in HUMAN_JOINTS:
        raise FileFormatError(t.path, f"[body_map].{human}: unknown human joint (expected one of {', '.join(HUMAN_JOINTS)})")
    sub = t.sub(human)
    offset = np.array(req_floats(sub, "offset", 3)) if "offset" in sub.data else np.zeros(3)
    parent = req(sub, "parent", str) if "parent" in sub.data else None
    if parent is not None and parent not in t.data:
        raise FileFormatError(t.path, f"[body_map].{human}.parent {parent!r} is not a key of [body_map]")
    weight = req(sub, "weight", float)
    if weight < 0:
        raise FileFormatError(t.path, f"[body_map].{human}.weight must be >= 0, got {weight}")
    return BodyPoint(human, req(sub, "link", str), offset, parent, weight)


def _foot(t: Table, side: str) -> FootSpec:
    sub = t.sub(side)
    corners = req(sub, "corners", list)
    ok = len(corners) >= 3 and all(isinstance(c, list) and len(c) == 3 for c in corners)
    arr = np.array(corners, dtype=float) if ok else np.zeros((0, 3))
    if not ok or not np.isfinite(arr).all():
        raise FileFormatError(t.path, f"[feet.{side}].corners must be >= 3 points [x, y, z] [m], got {corners!r}")
    return FootSpec(side, req(sub, "frame", str), arr)


def _hands(top: Table) -> dict[str, str]:
    """The optional ``[hands]`` table: side (``left`` / ``right``) -> robot reference ``"<package>:<id>"`` of a hand
    directory (:mod:`rwsdk.embodiments.package`), resolved when the humanoid retargets."""
    if "hands" not in top.data:
        return {}
    raw = top.data["hands"]
    if not isinstance(raw, dict) or not raw:
        raise FileFormatError(top.path, f"[hands] must be a table of side -> hand robot reference, got {raw!r}")
    out = {}
    for side, ref in raw.items():
        if side not in HAND_SIDES:
            raise FileFormatError(top.path, f"[hands].{side}: unknown side (expected one of {', '.join(HAND_SIDES)})")
        if not isinstance(ref, str) or ":" not in ref or ref.endswith(HAND_SIDES):
            raise FileFormatError(
                top.path, f'[hands].{side} must be a hand robot reference "<package>:<id>" without a side '
                f'(e.g. "rwsdk_hands:dex3"), got {ref!r}',
            )  # fmt: skip
        out[side] = ref
    return out


def _interaction(top: Table) -> tuple[tuple[HandPoint, ...], str]:
    """The optional ``[interaction]`` table: ``left_hand`` / ``right_hand`` = ``{link, offset, radius}`` and
    ``object_scale`` (one of :data:`OBJECT_SCALES`)."""
    if "interaction" not in top.data:
        return (), "keep"
    t = top.sub("interaction")
    unknown = sorted(set(t.data) - {"left_hand", "right_hand", "object_scale"})
    if unknown:
        raise FileFormatError(t.path, f"[interaction].{unknown[0]}: unknown key (expected left_hand, right_hand, object_scale)")
    scale = req(t, "object_scale", str) if "object_scale" in t.data else "keep"
    if scale not in OBJECT_SCALES:
        raise FileFormatError(t.path, f"[interaction].object_scale must be one of {', '.join(OBJECT_SCALES)}, got {scale!r}")
    points = []
    for side in ("left", "right"):
        if f"{side}_hand" not in t.data:
            continue
        sub = t.sub(f"{side}_hand")
        offset = np.array(req_floats(sub, "offset", 3)) if "offset" in sub.data else np.zeros(3)
        radius = req(sub, "radius", float) if "radius" in sub.data else 0.0
        if not np.isfinite(radius) or radius < 0:
            raise FileFormatError(t.path, f"[interaction].{side}_hand.radius must be a finite number >= 0, got {radius!r}")
        points.append(HandPoint(side, req(sub, "link", str), offset, float(radius)))
    return tuple(points), scale


def _srdf(kin: Table, model: ModelSource) -> str | None:
    """The optional ``[kinematics].collision_srdf``, relative to the model's root (inside the robot directory when
    the model ships in it)."""
    if "collision_srdf" not in kin.data:
        return None
    rel = req(kin, "collision_srdf", str)
    if model.root is not None:
        check_inside(model.root, rel, kin, "collision_srdf")
    return rel


def _refuse_placeholders(spec: HumanoidSpec) -> None:
    """A frame still named by the template placeholder cannot be retargeted to: name the keys to fill in."""
    keys = [("[kinematics].base_frame", spec.base_frame), ("[kinematics].torso_frame", spec.torso_frame)]
    keys += [(f"[feet.{f.side}].frame", f.frame) for f in spec.feet]
    keys += [(f"[body_map].{p.human}.link", p.link) for p in spec.body_map]
    todo = [k for k, v in keys if PLACEHOLDER.lower() in v.lower()]
    if todo:
        raise FileFormatError(
            spec.spec_path, f"still {PLACEHOLDER!r}, name the robot's link for: {', '.join(todo)} (see the robot's README.md)"
        )


def from_tables(top: Table, header: RobotHeader) -> HumanoidSpec:
    """The humanoid tables of a spec whose shared keys are ``header`` (called by :func:`rwsdk.embodiments.spec.load_spec`).

    Raises:
        FileFormatError: a required key is missing, or a value has the wrong type/shape.
    """
    path = top.path
    model = parse_model_source(top.sub("model"))
    kin = top.sub("kinematics")
    home_t = kin.sub("home")
    home = {k: req(home_t, k, float) for k in home_t.data}
    bm = top.sub("body_map")
    body_map = tuple(_point(bm, h) for h in bm.data)
    if "pelvis" not in bm.data or bm.data["pelvis"].get("parent") is not None:
        raise FileFormatError(path, "[body_map].pelvis is required and is the root (no parent)")
    feet_t = top.sub("feet")
    spec = HumanoidSpec(
        **header.fields(),
        dof=req(top, "dof", int),
        model=model,
        base_frame=req(kin, "base_frame", str),
        torso_frame=req(kin, "torso_frame", str),
        collision_srdf=_srdf(kin, model),
        home=home,
        feet=(_foot(feet_t, "left"), _foot(feet_t, "right")),
        body_map=body_map,
        retarget=retarget_weights(top.sub("retarget"), RETARGET_KEYS),
        hands=_hands(top),
        **dict(zip(("hand_points", "object_scale"), _interaction(top), strict=True)),
    )
    _refuse_placeholders(spec)
    return spec
