"""Arm + hand composite embodiments: the arm follows the human wrist, the hand follows the fingers.

A composite is data (a robot directory of kind ``arm+hand``, :mod:`rwsdk.embodiments.composite.spec`): a robot
reference to the arm, one to the hand, the sides, and where the palm sits on the arm's flange
(``mount = "model-root"``: the hand model file's world frame on the flange, for hand models written to be attached
at a flange, as robosuite's are, turned / shifted by the spec's optional ``[mount_offset]``).
One trajectory holds the arm columns then the hand columns.

*Base placement* (:meth:`ArmHandEmbodiment.placed_arm`): an arm spec places its base for its own gripper, whose flange
stands over the object (a top-down grasp at the canonical origin puts it ``|base xy|`` from the base: 0.45 m for
the UR5e). A composite's flange is where the human's wrist is, and a human hand reaches the object from the side
nearest the robot: on the TACO take the UR5e's flange targets stood 0.23-0.34 m from its base (elbow folded
2.4-3.0 rad), the arm missed the approach by up to 0.22 m and knocked the roller over. So the base is moved back
along its horizontal line to the object until the median flange target stands at the spec's distance (never
nearer than the spec); the arm's own yaw placement (``[base].placement``) then acts on that pose.
``metadata["arm"]["base_shift_m"]`` records the shift, ``metadata["base_pose"]`` the base the arm stood at.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.actions import CanonicalActions
from rwsdk.core.demo import HOIDemo
from rwsdk.core.grasp import GraspAction
from rwsdk.core.trajectory import RobotTrajectory
from rwsdk.embodiments.arm.embodiment import ArmEmbodiment
from rwsdk.embodiments.composite.spec import CompositeSpec
from rwsdk.embodiments.hand.embodiment import HandEmbodiment
from rwsdk.embodiments.robot_dir import RobotDirectoryEmbodiment
from rwsdk.embodiments.spec import load_spec
from rwsdk.errors import FileFormatError, ValidationError


class ArmHandEmbodiment(RobotDirectoryEmbodiment):
    """``<id>-<side>`` (``_`` in the id shown as ``-``): the spec's arm with one side of its hand on the flange."""

    # optional abilities, declared (rwsdk.plugins.protocols.Embodiment); info() lists them
    capabilities = frozenset({"joint_limits", "posed_model"})

    consumes = frozenset({"hand_keypoints", "objects"})  # what rwsdk.canonical_actions must make for it (rwsdk.actions)

    def __init__(self, spec: CompositeSpec, side: str):
        if side not in spec.sides:
            raise ValidationError("side", f"one of {list(spec.sides)} ({spec.spec_path})", repr(side))
        self.spec, self.side = spec, side
        self.spec_path = spec.spec_path
        self.title, self.tags = spec.name, spec.tags
        self.name = f"{spec.id.replace('_', '-')}-{side}"

    def __getstate__(self) -> dict[str, Any]:
        """Picklable: the arm, hand and mount are rebuilt on first use."""
        return {k: v for k, v in self.__dict__.items() if k not in ("arm", "hand", "mount")}

    @functools.cached_property
    def arm(self) -> ArmEmbodiment:
        return ArmEmbodiment(load_spec(self.spec.arm_directory, "arm"))

    @functools.cached_property
    def hand(self) -> HandEmbodiment:
        return HandEmbodiment(load_spec(self.spec.hand_directory, "hand"), self.side)

    @functools.cached_property
    def mount(self) -> NDArray[np.float64]:
        """(4, 4) T_flange_palm [m]: ``spec.mount_offset`` (the hand file's world frame in the flange frame) times
        the palm body's pose in the hand model file's world frame.

        Read with MuJoCo for MJCF models (Pinocchio's MJCF parser drops the pose of the top-level body,
        which is exactly the mounting rotation robosuite hands carry), with Pinocchio for URDF.
        """
        from rwsdk.embodiments.model_source import resolve

        sd = self.hand.side_spec
        path, _ = resolve(sd.model)
        if sd.model.format == "mjcf":
            import mujoco

            from rwsdk.conventions import make_pose, quat_wxyz_to_matrix

            model = mujoco.MjModel.from_xml_path(str(path))
            data = mujoco.MjData(model)
            mujoco.mj_kinematics(model, data)
            i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, sd.palm_frame)
            if i < 0:
                raise FileFormatError(path, f"no body {sd.palm_frame!r} to mount")
            return self.spec.mount_offset @ make_pose(quat_wxyz_to_matrix(data.xquat[i]), data.xpos[i])
        k = self.hand.kinematics
        return self.spec.mount_offset @ np.asarray(k.model.frames[k.palm_frame].placement.homogeneous)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(self.arm.spec.joints) + tuple(self.hand.kinematics.names)

    def info(self) -> dict[str, Any]:
        """Metadata of the pair: id, kind, maker, dof, licence, tags, side, model sources of arm and hand."""
        arm, hand = self.arm.info(), self.hand.info()
        lics = sorted({arm["licence"], hand["licence"]})
        model_lics = sorted({arm["model"]["licence"], hand["model"]["licence"]})
        dof = arm["dof"] + hand["dof"] if arm.get("dof") and hand.get("dof") else None
        return {
            "id": self.name,
            "name": f"{self.title} ({self.side})",
            "kind": "arm+hand",
            "composite": "arm+hand",
            "side": self.side,
            "dof": dof,
            "maker": f"{arm['maker']} + {hand['maker']}",
            "licence": " AND ".join(lics),
            "spec": str(self.spec_path),
            "tags": sorted({*self.tags, self.side}),
            "capabilities": sorted(self.capabilities),
            "arm": arm,
            "hand": hand,
            "model": {
                "upstream": f"arm: {arm['model']['upstream']}; hand: {hand['model']['upstream']}",
                "licence": " AND ".join(model_lics),
                "format": "composite",
            },
        }

    def joint_limits(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        (al, au), (hl, hu) = self.arm.joint_limits(), self.hand.joint_limits()
        return np.concatenate([al, hl]), np.concatenate([au, hu])

    def posed_model(self, trajectory: RobotTrajectory) -> Any:
        """The arm's model file posed by the arm columns with the hand's attached on its flange
        (:func:`rwsdk.embodiments.composite.posed.posed_composite`)."""
        from rwsdk.embodiments.composite.posed import posed_composite

        return posed_composite(self, trajectory)

    def placed_arm(self, flange: NDArray[np.float64]) -> tuple[ArmEmbodiment, float]:
        """The arm with its base moved back for the flange targets ``flange`` (N, 4, 4) [m] (module docstring), and
        the shift [m] (0.0: the arm itself, already far enough back or a base over the origin)."""
        s = self.arm.spec
        base = np.asarray(s.base.pose, float)
        r0 = float(np.linalg.norm(base[:2, 3]))
        if r0 < 1e-9 or not len(flange):
            return self.arm, 0.0
        r = float(np.median(np.linalg.norm(flange[:, :2, 3] - base[:2, 3], axis=1)))
        shift = max(0.0, r0 - r)
        if shift < 1e-6:
            return self.arm, 0.0
        pose = base.copy()
        pose[:2, 3] *= (r0 + shift) / r0  # along the base's horizontal line away from the object
        placed = copy.copy(self.arm)
        placed.spec = dataclasses.replace(s, base=dataclasses.replace(s.base, pose=pose))
        placed.__dict__["model"] = self.arm.model.with_base(pose)  # the cached model, re-placed (no reload)
        return placed, shift

    def retarget(
        self,
        demo: CanonicalActions | HOIDemo,
        *,
        hand: str = "right",
        objective: str = "vector",
        ik_backend: str = "builtin",
        **options: Any,
    ) -> RobotTrajectory:
        """Arm + hand joints for a canonical ``demo``: arm IK to the palm poses, hand retargeting of the fingers.

        ``options`` go to the hand's :meth:`~rwsdk.embodiments.hand.HandEmbodiment.retarget`. ``ee_poses`` are the arm TCP
        poses reached; ``pos_residual`` / ``rot_residual`` the arm's; the hand's metrics sit under
        ``metadata["hand_metrics"]`` and the arm's residuals under ``metadata["arm"]``.
        """
        demo = CanonicalActions.of(demo).demo  # the hand keypoints: no estimator needed
        ht = self.hand.retarget(demo, hand=hand, objective=objective, wrist="floating", **options)
        valid = np.isfinite(ht.pos_residual)
        flange = ht.ee_poses @ np.linalg.inv(self.mount)
        tcp = flange @ self.arm.spec.tcp
        grasp = GraspAction(
            side=hand,
            timestamps=ht.timestamps,
            ee_poses=np.where(valid[:, None, None], tcp, np.nan),
            closure=np.zeros(len(valid)),
            valid=valid,
            frame=demo.frame,
        )
        arm, shift = self.placed_arm(flange[valid])
        at = arm.retarget_actions(grasp, ik_backend=ik_backend)
        dof = len(self.arm.spec.joints)
        lo, hi = self.joint_limits()
        q = np.hstack([at.q[:, :dof], ht.q])
        meta = {
            "backend": ik_backend,
            "objective": objective,
            "hand_metrics": ht.metadata["hand_metrics"],
            "arm": {
                "mean_pos_err_m": float(np.nanmean(at.pos_residual)) if valid.any() else None,
                "max_pos_err_m": float(np.nanmax(at.pos_residual)) if valid.any() else None,
                "max_rot_err_rad": float(np.nanmax(at.rot_residual)) if valid.any() else None,
                "base_shift_m": shift,
            },
            "base_pose": at.metadata.get("base_pose"),
            "mount": self.spec.mount,
            "T_flange_palm": self.mount.tolist(),
            "arm_embodiment": self.arm.name,
            "hand_embodiment": self.hand.name,
        }
        return RobotTrajectory(
            embodiment=self.name,
            joint_names=self.joint_names,
            timestamps=ht.timestamps,
            q=q,
            ee_poses=at.ee_poses,
            pos_residual=at.pos_residual,
            rot_residual=at.rot_residual,
            converged=at.converged & ht.converged,
            limit_violation=((q < lo - 1e-9) | (q > hi + 1e-9)).any(axis=1),
            self_collision=at.self_collision,
            targets=at.targets,
            metadata=meta,
        )
