"""An arm + hand composite posed by its trajectory: the arm's :class:`rwsdk.kinematics.posed.PosedModel` with the
hand's ``attached``.

The arm's base is where the trajectory's TCP poses put it (the arm may have been placed per demo:
``T_base = ee_poses[0] @ inv(fk(q_arm[0])) @ base_pose``, since ``fk = base_pose @ chain @ tcp``); the palm sits at
the arm's flange (the TCP poses times the inverse TCP offset) times the composite's ``mount``.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from rwsdk.core.trajectory import RobotTrajectory
from rwsdk.embodiments.arm.posed import posed_arm
from rwsdk.errors import ValidationError
from rwsdk.kinematics.posed import PosedModel

if TYPE_CHECKING:
    from rwsdk.embodiments.composite.embodiment import ArmHandEmbodiment


def posed_composite(composite: ArmHandEmbodiment, trajectory: RobotTrajectory) -> PosedModel:
    """The posed arm with the posed hand attached, over ``trajectory``'s frames.

    Raises:
        ValidationError: the trajectory is not this composite's (columns), or has no TCP poses.
    """
    where = f"{composite.name}.posed_model(trajectory of {trajectory.embodiment!r})"
    if tuple(trajectory.joint_names) != tuple(composite.joint_names):
        raise ValidationError(where, f"{composite.name} columns", "other columns")
    if trajectory.ee_poses is None:
        raise ValidationError(where, "the arm's TCP poses (trajectory.ee_poses)", "none")
    q, tcp = np.asarray(trajectory.q, float), np.asarray(trajectory.ee_poses, float)
    arm, hand = composite.arm, composite.hand
    dof = arm.model.nq
    base = tcp[0] @ np.linalg.inv(arm.model.fk(q[0, :dof])) @ np.asarray(arm.model.base_pose)
    arm_pm = posed_arm(arm, q[:, :dof], tuple(trajectory.joint_names[:dof]), base)
    palm = tcp @ np.linalg.inv(arm.spec.tcp) @ composite.mount
    names = tuple(trajectory.joint_names[dof:])
    hand_traj = RobotTrajectory(
        embodiment=hand.name, joint_names=names, timestamps=trajectory.timestamps, q=q[:, dof:], ee_poses=palm
    )
    return dataclasses.replace(arm_pm, name=composite.name, attached=(hand.posed_model(hand_traj),))
