"""ArmEmbodiment: one generic arm + parallel-gripper embodiment built from a robot directory's spec.

Retargeting maps a :class:`rwsdk.GraspAction` (canonical frame; z = approach axis towards the object,
y = finger closing axis) to joint trajectories: the TCP targets are the grasp poses themselves, because
each spec's ``[tcp]`` rotation already gives the robot's TCP that convention; the model is placed at the
spec's base pose, so FK is in the canonical frame. Invalid grasp frames hold the previous solution and
are flagged not converged with NaN residuals.
"""

from __future__ import annotations

import dataclasses
import functools
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rwsdk.core.grasp import GraspAction
from rwsdk.core.trajectory import RobotTrajectory
from rwsdk.embodiments.arm.anchored import choose_anchor, solve_anchored
from rwsdk.embodiments.arm.holds import hold_indices
from rwsdk.embodiments.arm.spec import ArmSpec, load_spec
from rwsdk.embodiments.model_source import resolve, wheel_version
from rwsdk.errors import FrameMismatchError, ValidationError

if TYPE_CHECKING:
    from rwsdk.core.demo import HOIDemo
    from rwsdk.ik import IKOptions
    from rwsdk.kinematics import RobotModel

_IK_FIELDS = ("pos_weight", "rot_weight", "posture_weight", "smooth_weight", "pos_tol", "rot_tol", "max_iters", "seeds")


class ArmEmbodiment:
    """An arm with a parallel gripper, from ``spec``; the robot model loads on first use of :attr:`model`."""

    def __init__(self, spec: ArmSpec):
        bad = sorted(set(spec.retarget) - set(_IK_FIELDS))
        if bad:
            raise ValidationError(f"{spec.spec_path}: [retarget]", f"keys among {', '.join(_IK_FIELDS)}", repr(bad))
        self.spec = spec
        self.name = spec.id

    @classmethod
    def from_directory(cls, directory: str | Path) -> ArmEmbodiment:
        """Build from a robot directory (``spec.toml`` + ``README.md`` + ``LICENSE``)."""
        return cls(load_spec(Path(directory)))

    # --- model ---------------------------------------------------------------------------------

    @functools.cached_property
    def model(self) -> RobotModel:
        """The arm's :class:`rwsdk.kinematics.RobotModel`, placed at the base pose (FK in the canonical frame)."""
        from rwsdk.kinematics import RobotModel

        s = self.spec
        path, package_dirs = resolve(s.model)
        velocity = None if s.velocity_limit is None else dict(zip(s.joints, s.velocity_limit.tolist(), strict=True))
        with warnings.catch_warnings():
            if s.continuous_joints:  # declared in the spec: the +-2 pi stand-in limits are expected
                warnings.filterwarnings("ignore", message=".*have no finite position limits.*", category=UserWarning)
            return RobotModel.from_file(
                path, ee_frame=s.ee_frame, joints=s.joints, package_dirs=package_dirs, tcp_offset=s.tcp,
                base_pose=s.base.pose, name=s.id, velocity_limits=velocity,
            )  # fmt: skip

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Arm joints then driven gripper joints: the columns of a retargeted trajectory's q."""
        return self.spec.joints + self.spec.gripper.joints

    def ik_options(self, dt: float | None = None) -> IKOptions:
        """The spec's IK weights with the home posture as posture target and frame period ``dt`` [s]."""
        from rwsdk.ik import IKOptions

        return IKOptions(**self.spec.retarget, posture=tuple(self.spec.home.tolist()), dt=dt)  # type: ignore[arg-type]

    # --- metadata --------------------------------------------------------------------------------

    def info(self) -> dict[str, Any]:
        """Plain metadata (no model loading): id, kind, maker, dof, licence, tags, model source, gripper, base."""
        s = self.spec
        try:
            version: str | None = wheel_version(s.model.wheel)
        except Exception:  # not installed: say so instead of failing the listing
            version = None
        return {
            "id": s.id,
            "name": s.name,
            "kind": s.kind,
            "maker": s.maker,
            "dof": s.dof,
            "licence": s.licence,
            "tags": list(s.tags),
            "model": {**dataclasses.asdict(s.model), "wheel_version": version},
            "ee_frame": s.ee_frame,
            "joints": list(s.joints),
            "home": s.home.tolist(),
            "tcp_offset": s.tcp.tolist(),
            "gripper": s.gripper.to_dict(),
            "base": {"pose": s.base.pose.tolist(), "table_z": s.base.table_z, "reach_box": s.base.reach_box},
            "retarget": dict(s.retarget),
            "spec": str(s.spec_path),
        }

    # --- retargeting ----------------------------------------------------------------------------

    def retarget_actions(
        self, grasp: GraspAction, *, ik_backend: str = "builtin", options: IKOptions | None = None, anchor: int | None = None
    ) -> RobotTrajectory:
        """Joint trajectory (arm + gripper columns) following ``grasp`` (canonical frame).

        Args:
            grasp: gripper poses (T, 4, 4) and closure (T,) in the canonical frame.
            ik_backend: ``"builtin"``, ``"pink"``, ``"mink"`` or ``"placo"``.
            options: IK options; default :meth:`ik_options` with dt = the median frame period.
            anchor: frame solved first from the home posture (see :mod:`rwsdk.embodiments.arm.anchored`); default the
                valid frame nearest the canonical origin (the object at the first grasp).

        Raises:
            FrameMismatchError: ``grasp`` is not in the canonical frame.
        """
        from rwsdk.ik.errors_math import pose_errors

        if not isinstance(grasp, GraspAction):
            raise ValidationError(f"{self.name}.retarget_actions(grasp)", "an rwsdk.GraspAction", type(grasp).__name__)
        if grasp.frame != "canonical":
            raise FrameMismatchError("canonical", grasp.frame, f"{self.name}.retarget_actions")
        model = self.model
        t, n = grasp.timestamps, grasp.num_frames
        valid = np.asarray(grasp.valid, bool)
        if options is None:
            options = self.ik_options(float(np.median(np.diff(t))) if n > 1 else None)
        q_arm = np.tile(self.spec.home, (n, 1))
        pos = np.full(n, np.nan)
        rot = np.full(n, np.nan)
        converged = np.zeros(n, bool)
        collision = np.zeros(n, bool)
        ms, iters = 0.0, 0
        if anchor is not None and not (0 <= anchor < n and valid[anchor]):
            raise ValidationError(f"{self.name}.retarget_actions.anchor", f"a valid frame index in [0, {n})", repr(anchor))
        src = hold_indices(valid)
        closure_all = np.asarray(grasp.closure, float)
        if valid.any():
            targets = grasp.ee_poses[src]
            if anchor is None:
                anchor = choose_anchor(grasp.ee_poses, valid)
            sol = solve_anchored(model, targets, anchor, self.spec.home, ik_backend, options)
            q_arm = sol.q.copy()
            q_arm[~valid] = q_arm[src[~valid]]  # invalid frames hold the solution of the frame they copy
            p, r = pose_errors(model.fk_batch(q_arm[valid]), grasp.ee_poses[valid])
            pos[valid], rot[valid] = p, r
            converged[valid] = (p < options.pos_tol) & (r < options.rot_tol)
            collision = sol.self_collision[src] if sol.collision_checked else np.array([model.self_collision(q) for q in q_arm])
            ms, iters = 1e3 * sol.seconds / n, sol.iterations
        closure = closure_all[src] if valid.any() else np.zeros(n)
        q = np.hstack([q_arm, self.spec.gripper.joint_values(closure)])
        return RobotTrajectory(
            embodiment=self.name,
            joint_names=self.joint_names,
            timestamps=t,
            q=q,
            ee_poses=model.fk_batch(q_arm),
            gripper=closure,
            pos_residual=pos,
            rot_residual=rot,
            converged=converged,
            limit_violation=~model.within_limits(q_arm),
            self_collision=collision,
            targets=np.where(valid[:, None, None], grasp.ee_poses, np.nan),
            metadata={
                "backend": ik_backend,
                "ms_per_frame": ms,
                "iterations": iters,
                "valid_frames": int(valid.sum()),
                "anchor_frame": anchor,
                "hand": grasp.side,
                "model_source": f"{self.spec.model.wheel}:{self.spec.model.path}",
                "model_format": self.spec.model.format,
                "gripper_in_model": self.spec.gripper.in_model,
                "pos_tol_m": options.pos_tol,
                "rot_tol_rad": options.rot_tol,
            },
        )

    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) of the arm columns (the first ``dof`` columns of a trajectory); the gripper
        columns come from the stroke mapping and lie in their open..closed range by construction."""
        return self.model.lower.copy(), self.model.upper.copy()

    def retarget(
        self,
        demo: HOIDemo,
        *,
        hand: str = "right",
        ik_backend: str = "builtin",
        grasp_estimator: str = "robowheel_grasp",
        options: IKOptions | None = None,
        **estimator_options: Any,
    ) -> RobotTrajectory:
        """Retarget a canonical demo: the ``grasp_estimator`` plugin makes the GraspAction of ``hand``.

        ``estimator_options`` go to the estimator's ``estimate``; ``options`` are the IK options.
        """
        from rwsdk.plugins.registry import get_plugin

        if demo.frame != "canonical":
            raise FrameMismatchError("canonical", demo.frame, f"{self.name}.retarget (call rwsdk.canonicalize(demo) first)")
        grasp = get_plugin("estimator", grasp_estimator).estimate(demo, side=hand, **estimator_options)
        if not isinstance(grasp, GraspAction):
            raise ValidationError(f"estimator {grasp_estimator!r}.estimate", "a GraspAction", type(grasp).__name__)
        return self.retarget_actions(grasp, ik_backend=ik_backend, options=options)

    def __repr__(self) -> str:
        return f"ArmEmbodiment({self.name!r}, {self.spec.model.wheel}:{self.spec.model.path})"
