"""``robowheel_grasp``: the combined estimator the arm embodiments call.

``estimate(demo, side="right", **options) -> rwsdk.GraspAction``:

- ``ee_poses``, ``gesture``, ``valid`` from ``gripper_pose`` (:mod:`rwsdk_grasp.gripper_pose`);
- ``closure`` and ``segments`` from ``grasp_state_object`` when the demo has an object track whose
  position comes within ``near_radius`` (0.15 m) of the hand's palm centre, else from
  ``grasp_state_pinch`` (``state="object"`` / ``"pinch"`` forces one);
- ``frame`` = the demo's frame (canonical or world);
- object-aware refinements of the gripper poses (:mod:`rwsdk_grasp.align`), each off by default and each
  needing the object state: ``align_closing=True`` turns the gripper so it closes across the object's
  narrowest width (needs a mesh; ``align_ramp`` [s], ``align_max_deg`` tune it); ``approach_straight=True``
  reaches each grasp through a pre-grasp point 8 cm back along the approach axis and leaves the same way
  (docs/embodiments/arms.md has the replay numbers: they help pinch demos a lot and are not the default because
  they cost speed-2 demos); ``grasp_site=True`` puts the TCP on the object's local thin part where the hand
  touches it and closes across that part's thickness (:mod:`rwsdk_grasp.grasp_site`; needs a mesh; ``site_*``
  options tune it; replaces ``align_closing``; ``site_defaults=True`` marks the ``site_*`` options given as defaults
  for when the site is on, as an arm spec's ``[grasp] options`` carry them per gripper geometry: with the site off
  they are then left unused and named in ``metadata["grasp_site"]`` instead of raising). What each did is in ``metadata`` (``closing_alignment``,
  ``approach``, ``grasp_site``).

Options are routed by name: the ``gripper_pose`` options and the options of the chosen
grasp-state estimator (see their docs); an option neither knows is an error.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from rwsdk.core import GraspAction, HOIDemo
from rwsdk.errors import ValidationError
from rwsdk_grasp import grasp_object, grasp_pinch, grasp_site, gripper_pose
from rwsdk_grasp._inputs import check_options, hand_of, nearest_object, usable
from rwsdk_grasp.align import align_closing, approach_straight
from rwsdk_grasp.features import palm_centre
from rwsdk_grasp.grasp_object import GraspStateObject
from rwsdk_grasp.grasp_pinch import GraspStatePinch
from rwsdk_grasp.gripper_pose import GripperPoseEstimator

STATE_OPTIONS = {"object": grasp_object.OPTIONS, "pinch": grasp_pinch.OPTIONS}
ALIGN_OPTIONS = ("align_closing", "align_ramp", "align_max_deg", "approach_straight", "grasp_site", "site_defaults",
                 *grasp_site.OPTIONS)  # fmt: skip


class RobowheelGrasp:
    """Entry point ``robowheel_grasp`` (see the module doc)."""

    name = "robowheel_grasp"
    capabilities = frozenset({"demo_input"})  # estimate(demo): rwsdk.plugins.protocols.Estimator

    def estimate(self, demo: HOIDemo, side: str = "right", **options: Any) -> GraspAction:
        allowed = {"state", *ALIGN_OPTIONS, *gripper_pose.OPTIONS, *grasp_object.OPTIONS, *grasp_pinch.OPTIONS}
        check_options(self.name, options, allowed)
        align = {k: options.pop(k) for k in ALIGN_OPTIONS if k in options}
        for flag in ("align_closing", "approach_straight", "grasp_site", "site_defaults"):
            if not isinstance(align.get(flag, False), bool):
                raise ValidationError(f"robowheel_grasp.{flag}", "True or False", repr(align[flag]))
        hand = hand_of(demo, side, self.name)
        state = options.pop("state", "auto")
        if state not in ("auto", "object", "pinch"):
            raise ValidationError("robowheel_grasp.state", "'auto', 'object' or 'pinch'", repr(state))
        if state == "auto":
            ok = usable(hand)
            centre = palm_centre(np.where(ok[:, None, None], hand.keypoints, np.nan))
            named = options.get("object")
            near = demo.object(named) if named else nearest_object(demo, centre, ok, float(options.get("near_radius", 0.15)))
            state = "object" if near is not None else "pinch"
            if near is not None:
                options["object"] = near.name
        pose_opts = {k: v for k, v in options.items() if k in gripper_pose.OPTIONS}
        state_opts = {k: v for k, v in options.items() if k in STATE_OPTIONS[state]}
        unused = sorted(set(options) - set(pose_opts) - set(state_opts))
        if unused:
            raise ValidationError("robowheel_grasp options", f"options of gripper_pose or grasp_state_{state}", ", ".join(unused))
        poses = GripperPoseEstimator().estimate(demo, side, **pose_opts)
        grasp = (GraspStateObject() if state == "object" else GraspStatePinch()).estimate(demo, side, **state_opts)
        ee_poses, metadata = poses.poses, {}
        site_opts = {k: align[k] for k in grasp_site.OPTIONS if k in align}
        if align.get("grasp_site", False):
            if align.get("align_closing", False):
                raise ValidationError(
                    "robowheel_grasp.grasp_site / align_closing", "one of them (the grasp site sets the closing axis)", "both"
                )
            ee_poses, closure, metadata["grasp_site"] = self._site(
                demo, side, ee_poses, grasp, state, options.get("object"), site_opts
            )
            grasp = dataclasses.replace(grasp, closure=closure)
        elif site_opts and align.get("site_defaults", False):
            metadata["grasp_site"] = f"not applied (grasp_site off): the site defaults {sorted(site_opts)} left unused"
        elif site_opts:
            raise ValidationError("robowheel_grasp." + " / ".join(site_opts), "grasp_site=True with them", "grasp_site off")
        if align.get("align_closing", False):
            ee_poses, metadata["closing_alignment"] = self._align(
                demo, ee_poses, grasp.segments, state, options.get("object"), align
            )
        elif "align_ramp" in align or "align_max_deg" in align:
            raise ValidationError(
                "robowheel_grasp.align_ramp / align_max_deg", "align_closing=True with them", "align_closing off"
            )
        held = options.get("object") if state == "object" else None
        if align.get("approach_straight", False):
            if held is None:
                metadata["approach"] = "not applied: the grasp state did not come from an object"
            else:
                ee_poses, metadata["approach"] = approach_straight(demo, ee_poses, grasp.closure, grasp.segments, held)
        return GraspAction(
            side=side,
            timestamps=demo.timestamps,
            ee_poses=ee_poses,
            closure=grasp.closure,
            gesture=poses.gesture,
            valid=poses.valid,
            segments=grasp.segments,
            frame=demo.frame,
            metadata=metadata,
        )

    @staticmethod
    def _site(
        demo: HOIDemo, side: str, poses: np.ndarray, grasp: Any, state: str, name: str | None, opts: dict[str, Any]
    ) -> tuple[np.ndarray, np.ndarray, Any]:  # fmt: skip
        """:func:`rwsdk_grasp.grasp_site.grasp_site` where it applies (poses, closure, record); else the poses, the
        closure and the reason it does not."""
        if state != "object" or name is None:
            return poses, grasp.closure, "not applied: the grasp state did not come from an object"
        if demo.object(name).mesh is None:
            return poses, grasp.closure, f"not applied: object {name!r} has no mesh"
        kw = {k.removeprefix("site_"): v for k, v in opts.items()}
        out, closure, done = grasp_site.grasp_site(demo, side, poses, grasp.closure, grasp.segments, name, **kw)
        return out, closure, [s.as_dict() for s in done]

    @staticmethod
    def _align(
        demo: HOIDemo, poses: np.ndarray, segments: tuple, state: str, name: str | None, align: dict[str, Any]
    ) -> tuple[np.ndarray, Any]:  # fmt: skip
        """:func:`rwsdk_grasp.align.align_closing` where it applies; else the poses and the reason it does not."""
        if state != "object" or name is None:
            return poses, "not applied: the grasp state did not come from an object"
        if demo.object(name).mesh is None:
            return poses, f"not applied: object {name!r} has no mesh"
        kw = {}
        if "align_ramp" in align:
            kw["ramp"] = float(align["align_ramp"])
        if "align_max_deg" in align:
            kw["max_angle"] = float(np.deg2rad(align["align_max_deg"]))
        out, done = align_closing(demo, poses, segments, name, **kw)
        return out, [a.as_dict() for a in done]
