"""Canonical actions: the stage between ``canonicalize`` and the embodiments (README diagram, in code).

``canonical_actions(demo)`` turns a demo into what every embodiment kind consumes, in the canonical frame A:

- gripper actions (:class:`rwsdk.GraspAction`: gripper pose + closure + grasp segments) per hand side, made by a
  grasp estimator plugin (default ``robowheel_grasp``) for the embodiments that consume them (arms);
- hand keypoints (the demo's :class:`rwsdk.HandTrack` s) for dexterous hands and arm + hand composites;
- body targets (the demo's :class:`rwsdk.BodyTrack`) and hands for humanoids;
- the objects' trajectories (the demo's :class:`rwsdk.ObjectTrack` s).

Estimators run here and only here: an embodiment never calls the registry. What ran, from which distribution and
with which options, is kept in :attr:`CanonicalActions.provenance`, and :func:`rwsdk.retarget` copies it into the
trajectory's ``metadata["canonical_actions"]``. An embodiment declares what it consumes in its class attribute
``consumes`` (:data:`CONSUMES`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from rwsdk.canonical import canonicalize
from rwsdk.conventions import HAND_SIDES
from rwsdk.core.demo import HOIDemo
from rwsdk.core.grasp import GraspAction
from rwsdk.errors import ValidationError
from rwsdk.plugins.registry import Registry, default_registry

CONSUMES = ("gripper_actions", "hand_keypoints", "body", "objects")
DEFAULT_GRASP_ESTIMATOR = "robowheel_grasp"
PENETRATION_RESOLVER = "penetration_resolver"  # the estimator of the optional hand-object penetration stage


@dataclass(frozen=True, eq=False)
class CanonicalActions:
    """What embodiments consume, from one demo in the canonical frame.

    Attributes:
        demo: the demo in the canonical frame (hand keypoints, body, objects, segments, timestamps).
        grasps: side -> gripper actions (canonical frame), for the sides asked of :func:`canonical_actions`.
        provenance: JSON-ready record of the stage: the canonical frame, and per side the grasp estimator, its
            distribution and version, and the options it ran with.
    """

    demo: HOIDemo
    grasps: Mapping[str, GraspAction] = field(default_factory=dict)
    provenance: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.demo, HOIDemo):
            raise ValidationError("CanonicalActions.demo", "an rwsdk.HOIDemo", type(self.demo).__name__)
        for side, grasp in self.grasps.items():
            if side not in HAND_SIDES or not isinstance(grasp, GraspAction) or grasp.side != side:
                raise ValidationError(
                    f"CanonicalActions.grasps[{side!r}]", f"a GraspAction of a hand side {HAND_SIDES}", repr(grasp)
                )
            if grasp.frame != self.demo.frame:
                raise ValidationError(f"CanonicalActions.grasps[{side!r}].frame", self.demo.frame, grasp.frame)
        object.__setattr__(self, "grasps", MappingProxyType(dict(self.grasps)))
        object.__setattr__(self, "provenance", MappingProxyType(dict(self.provenance)))

    @property
    def frame(self) -> str:
        """The frame every part is in (``"canonical"`` when made by :func:`canonical_actions`)."""
        return self.demo.frame

    @property
    def num_frames(self) -> int:
        return self.demo.num_frames

    @classmethod
    def of(cls, demo: HOIDemo) -> CanonicalActions:
        """The actions of ``demo`` that need no estimator (hand keypoints, body, objects), in the demo's own frame."""
        if isinstance(demo, CanonicalActions):
            return demo
        if not isinstance(demo, HOIDemo):
            raise ValidationError("canonical actions", "an rwsdk.HOIDemo or rwsdk.CanonicalActions", type(demo).__name__)
        return cls(demo, {}, {"frame": demo.frame, "grasp_estimators": {}})

    def grasp(self, side: str, consumer: str) -> GraspAction:
        """The gripper actions of ``side``.

        Raises:
            ValidationError: (naming ``consumer``) they were not made; the message says how to make them.
        """
        if side not in self.grasps:
            raise ValidationError(
                f"{consumer}: gripper actions of the {side} hand",
                f"rwsdk.canonical_actions(demo, hands=[{side!r}]) (or rwsdk.retarget(demo, embodiment, hand={side!r}))",
                f"actions with gripper actions for {sorted(self.grasps) or 'no side'}",
            )
        return self.grasps[side]


def _estimator_record(reg: Registry, name: str) -> dict[str, Any]:
    rec = reg.record("estimator", name)
    return {"name": name, "distribution": rec.distribution, "version": rec.version}


def penetration_stage(demo: HOIDemo, options: Mapping[str, Any] | None = None, registry: Registry | None = None) -> HOIDemo:
    """The demo (canonicalized first) with its hands moved out of the objects by the ``penetration_resolver``
    estimator, and what ran in ``provenance["penetration_resolver"]``: estimator, distribution, version, options,
    ``depth_before_max_m`` / ``depth_after_max_m`` [m] (deepest hand-object penetration over all frames and hands)
    and ``frames_changed``. A demo without an object mesh is returned unchanged with ``{"ran": False, "reason": ...}``
    recorded (the stage runs wherever a mesh exists); a demo that already carries the record is returned as is.

    Raises:
        PluginNotFoundError: the resolver (distribution rwsdk-physical) is not installed.
        ValidationError: the estimator returned no demo.
    """
    import numpy as np

    canon = demo if demo.frame == "canonical" else canonicalize(demo)[0]
    if PENETRATION_RESOLVER in canon.provenance:
        return canon
    if not any(o.mesh is not None for o in canon.objects):
        record: dict[str, Any] = {"ran": False, "reason": "no object with a mesh"}
        return canon.replace(provenance={**canon.provenance, PENETRATION_RESOLVER: record})
    reg = registry or default_registry()
    rep = reg.get("estimator", PENETRATION_RESOLVER).estimate(canon, **dict(options or {}))
    moved = getattr(rep, "demo", None)
    if not isinstance(moved, HOIDemo):
        raise ValidationError(f"estimator {PENETRATION_RESOLVER!r}.estimate(...).demo", "an rwsdk.HOIDemo", type(moved).__name__)

    def deepest(depths: Any) -> float | None:
        d = np.asarray(depths, float)
        return None if not np.isfinite(d).any() else float(np.nanmax(d))

    record = {
        **_estimator_record(reg, PENETRATION_RESOLVER), "ran": True, "options": dict(getattr(rep, "options", {})),
        "depth_before_max_m": deepest(rep.depth_before_max), "depth_after_max_m": deepest(rep.depth_after_max),
        "frames_changed": int(np.asarray(rep.changed).any(axis=1).sum()),
    }  # fmt: skip
    return moved.replace(provenance={**moved.provenance, PENETRATION_RESOLVER: record})


def canonical_actions(
    demo: HOIDemo,
    *,
    hands: tuple[str, ...] | list[str] = ("right",),
    grasp_estimator: str = DEFAULT_GRASP_ESTIMATOR,
    estimator_options: Mapping[str, Any] | None = None,
    resolve_penetration: bool | Mapping[str, Any] = False,
    registry: Registry | None = None,
) -> CanonicalActions:
    """The canonical actions of ``demo`` (canonicalized first when it is not in the canonical frame).

    Args:
        hands: the sides to make gripper actions for (``()``: none, e.g. for hands and humanoids only).
        grasp_estimator: the estimator plugin that makes them (``estimate(demo, side=...) -> GraspAction``).
        estimator_options: options of that estimator (an arm's spec ``[grasp]`` defaults are merged in by
            :func:`rwsdk.retarget`, a given option wins).
        resolve_penetration: True (or the resolver's options) runs :func:`penetration_stage` first; its record,
            also of a demo that went through the stage before, is ``provenance["penetration_resolver"]``.

    Raises:
        ValidationError: an unknown side, or the estimator returned something that is not a GraspAction.
        PluginNotFoundError: no such estimator is installed.
    """
    if isinstance(demo, CanonicalActions):
        raise ValidationError("canonical_actions(demo)", "an rwsdk.HOIDemo", "CanonicalActions (already made)")
    if not isinstance(demo, HOIDemo):
        raise ValidationError("canonical_actions(demo)", "an rwsdk.HOIDemo", type(demo).__name__)
    bad = [s for s in hands if s not in HAND_SIDES]
    if bad:
        raise ValidationError("canonical_actions.hands", f"sides among {HAND_SIDES}", repr(bad))
    canon = demo if demo.frame == "canonical" else canonicalize(demo)[0]
    reg = registry or default_registry()
    if resolve_penetration:
        resolver = resolve_penetration if isinstance(resolve_penetration, Mapping) else None
        canon = penetration_stage(canon, resolver, reg)
    options = dict(estimator_options or {})
    grasps: dict[str, GraspAction] = {}
    records: dict[str, Any] = {}
    for side in dict.fromkeys(hands):
        grasp = reg.get("estimator", grasp_estimator).estimate(canon, side=side, **options)
        if not isinstance(grasp, GraspAction):
            raise ValidationError(f"estimator {grasp_estimator!r}.estimate", "a GraspAction", type(grasp).__name__)
        grasps[side] = grasp
        records[side] = {**_estimator_record(reg, grasp_estimator), "options": options}
    provenance: dict[str, Any] = {"frame": "canonical", "grasp_estimators": records}
    if PENETRATION_RESOLVER in canon.provenance:
        provenance[PENETRATION_RESOLVER] = canon.provenance[PENETRATION_RESOLVER]
    return CanonicalActions(canon, grasps, provenance)
