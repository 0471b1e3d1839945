"""The objects a humanoid trajectory carries: the demo's object tracks in the robot's world frame.

:func:`object_tracks_for` is the one place the humanoid retargeting decides where the demo's objects are on the
robot's frames. For now it passes the demo's object poses through unchanged (the canonical frame is the robot's
world frame, so the box stays on the human's path while the smaller robot walks a shorter one); the interaction
solve of issue 17 replaces it with the objects retargeted with the body.
"""

from __future__ import annotations

from typing import Any

from rwsdk.core.object import ObjectTrack
from rwsdk.core.trajectory import RobotTrajectory, objects_on_clock


def object_tracks_for(demo: Any, traj: RobotTrajectory) -> tuple[ObjectTrack, ...]:
    """The demo's objects (canonical frame, its clock) on ``traj``'s frames, poses unchanged (a pass-through).

    Args:
        demo: the canonical :class:`rwsdk.HOIDemo` the trajectory was retargeted from.
        traj: the humanoid's trajectory (its world frame = the canonical frame).
    """
    return objects_on_clock(traj, demo.objects)
