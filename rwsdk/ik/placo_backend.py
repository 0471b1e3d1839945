"""placo backend: KinematicsSolver with a soft frame task on ee_frame, a soft joints (posture) task,
joint limits, the floating base and every locked joint masked; one QP per ``solve(True)``, iterated per
frame by :mod:`rwsdk.ik.differential`. URDF sources are loaded from their URDF text with visual and
collision elements removed (written to a temporary file); MJCF sources with placo's ``Flags.mjcf``
parser (placo prints a line to the C stdout when it does, which is redirected to stderr). q is mapped
by joint name."""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rwsdk.ik.backends import BackendInfo, BackendOutput

if TYPE_CHECKING:
    from rwsdk.ik.options import IKOptions
    from rwsdk.kinematics.model import RobotModel

INFO = BackendInfo(
    name="placo",
    requires=("placo", "numba"),
    formats=("urdf", "mjcf"),
    velocity_limits=False,
    collision_avoidance=False,
    description="placo KinematicsSolver (soft tasks, joint limits), iterated to tolerance per frame",
)


def unsupported(model: RobotModel) -> str | None:
    """placo needs URDF text or an MJCF file, and no continuous joints."""
    if model.source_format == "urdf" and not model.urdf_xml:
        return f"no URDF text for {model.name} ({model.source_path})"
    if model.continuous.any():  # unbounded angles: this backend wraps / bounds them (builtin keeps turns)
        return f"continuous joints {[n for n, c in zip(model.joint_names, model.continuous) if c]}: use backend 'builtin'"
    return None


@contextlib.contextmanager
def _stdout_to_stderr() -> Iterator[None]:
    """Send the C-level stdout to stderr for the duration (placo's loaders print progress lines)."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def _load_robot(model: RobotModel):
    """placo.RobotWrapper of the model's file, cached on the model (loading an MJCF with meshes takes ~1 s)."""
    if "placo" not in model.backend_cache:
        model.backend_cache["placo"] = _read_robot(model)
    return model.backend_cache["placo"]


def _read_robot(model: RobotModel):
    import placo

    from rwsdk.kinematics.loading import strip_geometry

    with _stdout_to_stderr():
        if model.source_format == "mjcf":
            return placo.RobotWrapper(model.source_path, placo.Flags.mjcf | placo.Flags.ignore_collisions)
        with tempfile.TemporaryDirectory(prefix="rwsdk-placo-") as tmp:
            path = Path(tmp) / "robot.urdf"
            path.write_text(strip_geometry(model.urdf_xml or ""))
            return placo.RobotWrapper(str(path), placo.Flags.ignore_collisions)


class _PlacoStep:
    def __init__(self, model: RobotModel, options: IKOptions):
        import placo

        self.model = model
        self.robot = _load_robot(model)
        self.qadr = np.array([self.robot.get_joint_offset(n) for n in model.joint_names], dtype=np.int64)
        self.solver = placo.KinematicsSolver(self.robot)
        self.solver.mask_fbase(True)
        for name, value in model.locked_values.items():
            self.robot.set_joint(name, value)
            self.solver.mask_dof(name)
        self.q_full = self.robot.state.q.copy()
        self.frame_task = self.solver.add_frame_task(model.ee_frame, np.eye(4))
        self.frame_task.configure(
            "frame", "soft", options.pos_weight**2, options.rot_weight**2
        )  # placo weights squared residuals
        self.posture_task = self.solver.add_joints_task()
        self.posture_task.configure("posture", "soft", options.posture_weight**2)
        if options.smooth_weight > 0:
            self.solver.add_regularization_task(options.smooth_weight**2)

    def set_target(self, tcp_target: np.ndarray, posture: np.ndarray) -> None:
        self.frame_task.T_world_frame = self.model.ee_target_in_root(tcp_target)
        self.posture_task.set_joints({n: float(v) for n, v in zip(self.model.joint_names, posture, strict=True)})

    def step(self, q: np.ndarray) -> np.ndarray:
        full = self.q_full.copy()
        full[self.qadr] = q
        self.robot.state.q = full
        self.robot.update_kinematics()
        self.solver.solve(True)
        return np.asarray(self.robot.state.q)[self.qadr].copy()


def solve(model: RobotModel, targets: np.ndarray, q_init: np.ndarray, options: IKOptions) -> BackendOutput:
    """Sequence IK with placo; same signature and semantics as every backend."""
    from rwsdk.ik.differential import run_frames

    return run_frames(model, targets, q_init, options, _PlacoStep(model, options))
