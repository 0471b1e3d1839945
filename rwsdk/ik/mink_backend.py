"""mink backend (MuJoCo + qpsolvers): FrameTask on the ee body/site, PostureTask, optional DampingTask,
ConfigurationLimit, and a DofFreezingTask constraint holding every joint the RobotModel locks; one QP
(daqp) per iteration with a unit step, iterated per frame by :mod:`rwsdk.ik.differential`. Joint order is
mapped explicitly by name between the RobotModel and MuJoCo's qpos / dof layout."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from rwsdk.errors import BackendUnavailableError
from rwsdk.ik.backends import BackendInfo, BackendOutput

if TYPE_CHECKING:
    from rwsdk.ik.options import IKOptions
    from rwsdk.kinematics.model import RobotModel

INFO = BackendInfo(
    name="mink",
    requires=("mink", "mujoco", "qpsolvers", "daqp", "numba"),
    formats=("urdf", "mjcf"),
    velocity_limits=False,
    collision_avoidance=False,
    description="mink differential IK on a MuJoCo model of the same file (QP per iteration, daqp)",
)
QP_SOLVER = "daqp"


def unsupported(model: RobotModel) -> str | None:
    """mink needs URDF text (to compile with MuJoCo) or an MJCF file, and no continuous joints."""
    if model.source_format == "urdf" and not model.urdf_xml:
        return "no URDF text to compile with MuJoCo"
    if model.continuous.any():  # unbounded angles: this backend wraps / bounds them (builtin keeps turns)
        return f"continuous joints {[n for n, c in zip(model.joint_names, model.continuous) if c]}: use backend 'builtin'"
    return None


class _MinkStep:
    def __init__(self, model: RobotModel, options: IKOptions):
        import mink
        import mujoco

        from rwsdk.ik.mujoco_model import build_mujoco_model, frame_of

        self.mink, self.model = mink, model
        if "mink" not in model.backend_cache:  # compiling the MuJoCo model is the expensive part: once per model
            model.backend_cache["mink"] = build_mujoco_model(model)
        mj = model.backend_cache["mink"]
        self.mj = mj
        kind, _ = frame_of(mj, model.ee_frame)
        self.qadr = np.zeros(model.nq, dtype=np.int64)
        for i, name in enumerate(model.joint_names):
            jid = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise BackendUnavailableError("mink", f"joint {name!r} is not in the MuJoCo model of {model.source_path}")
            self.qadr[i] = mj.jnt_qposadr[jid]
        self.q_full = mj.qpos0.copy()
        for name, value in model.locked_values.items():
            jid = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid >= 0:
                self.q_full[mj.jnt_qposadr[jid]] = value
        controlled_dofs = {int(mj.jnt_dofadr[mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, n)]) for n in model.joint_names}
        frozen = [d for d in range(mj.nv) if d not in controlled_dofs]
        self.constraints = [mink.DofFreezingTask(mj, dof_indices=frozen)] if frozen else []
        self.frame_task = mink.FrameTask(
            model.ee_frame, kind, position_cost=options.pos_weight, orientation_cost=options.rot_weight
        )
        posture_cost = np.zeros(mj.nv)
        posture_cost[sorted(controlled_dofs)] = options.posture_weight
        self.posture_task = mink.PostureTask(mj, cost=posture_cost)
        self.tasks: list[Any] = [self.frame_task, self.posture_task]
        if options.smooth_weight > 0:
            self.tasks.append(mink.DampingTask(mj, cost=options.smooth_weight))
        self.limits = [mink.ConfigurationLimit(mj)]
        self.conf = mink.Configuration(mj, self.q_full.copy())

    def _full(self, q: np.ndarray) -> np.ndarray:
        full = self.q_full.copy()
        full[self.qadr] = q
        return full

    def set_target(self, tcp_target: np.ndarray, posture: np.ndarray) -> None:
        self.frame_task.set_target(self.mink.SE3.from_matrix(self.model.ee_target_in_root(tcp_target)))
        self.posture_task.set_target(self._full(posture))

    def step(self, q: np.ndarray) -> np.ndarray:
        self.conf.update(self._full(q))
        v = self.mink.solve_ik(self.conf, self.tasks, 1.0, QP_SOLVER, limits=self.limits, constraints=self.constraints)
        return self.conf.integrate(v, 1.0)[self.qadr]


def solve(model: RobotModel, targets: np.ndarray, q_init: np.ndarray, options: IKOptions) -> BackendOutput:
    """Sequence IK with mink; same signature and semantics as every backend."""
    from rwsdk.ik.differential import run_frames

    return run_frames(model, targets, q_init, options, _MinkStep(model, options))
