"""pink backend (pin-pink + qpsolvers): FrameTask on the RobotModel's TCP frame, PostureTask, optional
DampingTask, ConfigurationLimit; one QP (daqp) per iteration with a unit step (dt = 1), iterated per
frame by :mod:`rwsdk.ik.differential`. Works on the RobotModel's own reduced Pinocchio model, so URDF and
MJCF sources are both handled and the joint order is Pinocchio's (mapped explicitly)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from rwsdk.ik.backends import BackendInfo, BackendOutput

if TYPE_CHECKING:
    from rwsdk.ik.options import IKOptions
    from rwsdk.kinematics.model import RobotModel

INFO = BackendInfo(
    name="pink",
    requires=("pink", "qpsolvers", "daqp", "pinocchio", "numba"),
    formats=("urdf", "mjcf"),
    velocity_limits=False,
    collision_avoidance=False,
    description="pin-pink differential IK (QP per iteration, daqp), iterated to tolerance per frame",
)
QP_SOLVER = "daqp"


def unsupported(model: RobotModel) -> str | None:
    """pink runs on a RobotModel's Pinocchio model, without continuous joints."""
    if model.continuous.any():  # unbounded angles: this backend wraps / bounds them (builtin keeps turns)
        return f"continuous joints {[n for n, c in zip(model.joint_names, model.continuous) if c]}: use backend 'builtin'"
    return None


class _PinkStep:
    def __init__(self, model: RobotModel, options: IKOptions):
        import pink
        from pink.limits import ConfigurationLimit
        from pink.tasks import DampingTask, FrameTask, PostureTask

        from rwsdk.kinematics.build import TCP_FRAME

        self.pink, self.model = pink, model
        self.pin_model = model.pin_model
        self.data = self.pin_model.createData()
        self.frame_task = FrameTask(TCP_FRAME, position_cost=options.pos_weight, orientation_cost=options.rot_weight)
        self.posture_task = PostureTask(cost=options.posture_weight)
        self.tasks: list[Any] = [self.frame_task, self.posture_task]
        if options.smooth_weight > 0:
            self.tasks.append(DampingTask(cost=options.smooth_weight))
        self.limits = [ConfigurationLimit(self.pin_model)]
        self.conf = pink.Configuration(self.pin_model, self.data, model.to_pin(model.neutral()), copy_data=False)

    def set_target(self, tcp_target: np.ndarray, posture: np.ndarray) -> None:
        import pinocchio as pin

        from rwsdk.conventions import invert_pose

        self.frame_task.set_target(pin.SE3(invert_pose(self.model.base_pose) @ tcp_target))
        self.posture_task.set_target(self.model.to_pin(posture))

    def step(self, q: np.ndarray) -> np.ndarray:
        self.conf.update(self.model.to_pin(q))
        v = self.pink.solve_ik(self.conf, self.tasks, 1.0, solver=QP_SOLVER, limits=self.limits, safety_break=False)
        return self.model.from_pin(self.conf.integrate(v, 1.0))


def solve(model: RobotModel, targets: np.ndarray, q_init: np.ndarray, options: IKOptions) -> BackendOutput:
    """Sequence IK with pink; same signature and semantics as every backend."""
    from rwsdk.ik.differential import run_frames

    return run_frames(model, targets, q_init, options, _PinkStep(model, options))
