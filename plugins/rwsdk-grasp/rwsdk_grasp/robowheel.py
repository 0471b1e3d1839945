"""``robowheel_grasp``: the combined estimator the arm embodiments call.

``estimate(demo, side="right", **options) -> rwsdk.GraspAction``:

- ``ee_poses``, ``gesture``, ``valid`` from ``gripper_pose`` (:mod:`rwsdk_grasp.gripper_pose`);
- ``closure`` and ``segments`` from ``grasp_state_object`` when the demo has an object track whose
  position comes within ``near_radius`` (0.15 m) of the hand's palm centre, else from
  ``grasp_state_pinch`` (``state="object"`` / ``"pinch"`` forces one);
- ``frame`` = the demo's frame (canonical or world).

Options are routed by name: the ``gripper_pose`` options and the options of the chosen
grasp-state estimator (see their docs); an option neither knows is an error.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rwsdk.core import GraspAction, HOIDemo
from rwsdk.errors import ValidationError
from rwsdk_grasp import grasp_object, grasp_pinch, gripper_pose
from rwsdk_grasp._inputs import check_options, hand_of, nearest_object, usable
from rwsdk_grasp.features import palm_centre
from rwsdk_grasp.grasp_object import GraspStateObject
from rwsdk_grasp.grasp_pinch import GraspStatePinch
from rwsdk_grasp.gripper_pose import GripperPoseEstimator

STATE_OPTIONS = {"object": grasp_object.OPTIONS, "pinch": grasp_pinch.OPTIONS}


class RobowheelGrasp:
    """Entry point ``robowheel_grasp`` (see the module doc)."""

    name = "robowheel_grasp"

    def estimate(self, demo: HOIDemo, side: str = "right", **options: Any) -> GraspAction:
        allowed = {"state", *gripper_pose.OPTIONS, *grasp_object.OPTIONS, *grasp_pinch.OPTIONS}
        check_options(self.name, options, allowed)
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
        return GraspAction(
            side=side,
            timestamps=demo.timestamps,
            ee_poses=poses.poses,
            closure=grasp.closure,
            gesture=poses.gesture,
            valid=poses.valid,
            segments=grasp.segments,
            frame=demo.frame,
        )
