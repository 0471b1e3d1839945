"""HumanoidEmbodiment: one generic floating-base humanoid built from a robot directory's spec.

``retarget(demo)`` takes a canonical demo with a body track (BVH, SMPL-H joints...), scales it to the
robot, detects foot contacts from the human and solves whole-body IK. The trajectory's ``q`` holds the
``dof`` actuated joints, then 7 documented base columns: ``floating_base_x/y/z`` [m] and
``floating_base_qw/qx/qy/qz`` (unit quaternion, scalar first, qw >= 0) of the spec's base frame in the
canonical frame (:func:`rwsdk.embodiments.humanoid.model.configurations` turns q back into Pinocchio configurations).
``pos_residual`` is the per-frame mean keypoint error after scaling [m]; ``rot_residual`` the base
orientation error [rad]; ``ee_poses`` the pose of ``hand``'s wrist point; ``metadata["humanoid_metrics"]``
the metrics of :mod:`rwsdk.embodiments.humanoid.metrics`.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rwsdk.conventions import rotation_angle
from rwsdk.core.trajectory import RobotTrajectory
from rwsdk.embodiments.humanoid.spec import HumanoidSpec
from rwsdk.embodiments.model_source import installed_version, resolve
from rwsdk.embodiments.robot_dir import RobotDirectoryEmbodiment
from rwsdk.embodiments.spec import load_spec
from rwsdk.errors import FrameMismatchError, ValidationError

if TYPE_CHECKING:
    from rwsdk.actions import CanonicalActions
    from rwsdk.core.demo import HOIDemo
    from rwsdk.embodiments.humanoid.model import HumanoidModel
    from rwsdk.embodiments.humanoid.pipeline import SequenceResult

BASE_COLUMNS = (
    "floating_base_x",
    "floating_base_y",
    "floating_base_z",
    "floating_base_qw",
    "floating_base_qx",
    "floating_base_qy",
    "floating_base_qz",
)
_WEIGHTS = {"pelvis_rot_weight": "base_rot", "torso_rot_weight": "torso_rot", "foot_weight": "foot", "foot_flat": "flat",
            "ground_weight": "ground", "posture_weight": "posture", "smooth_weight": "smooth",
            "max_iters": "max_iters", "self_collision_weight": "self_collision",
            "velocity_limits": "velocity_limits", "damping": "damping", "contact_weight": "contact",
            "penetration_weight": "penetration", "grip_weight": "grip"}  # fmt: skip


class HumanoidEmbodiment(RobotDirectoryEmbodiment):
    """A floating-base humanoid from ``spec``; the Pinocchio model loads on first use of :attr:`model`."""

    # optional abilities, declared (rwsdk.plugins.protocols.Embodiment); info() lists them
    capabilities = frozenset({"frame_kinematics", "joint_limits", "posed_model"})

    consumes = frozenset({"body", "hand_keypoints", "objects"})  # what rwsdk.canonical_actions must make for it (rwsdk.actions)

    def __init__(self, spec: HumanoidSpec):
        self.spec = spec
        self.name = spec.id

    @classmethod
    def from_directory(cls, directory: str | Path) -> HumanoidEmbodiment:
        return cls(load_spec(Path(directory), "humanoid"))

    def __getstate__(self) -> dict[str, Any]:
        """Pickle the spec only: the lazily built Pinocchio model and collision geometry (not picklable
        for every source, e.g. H1's MJCF and coal's GeometryData) are rebuilt on first use."""
        lazy = ("model", "collision_geometry", "self_spheres", "hands", "body_model")
        return {k: v for k, v in self.__dict__.items() if k not in lazy}

    @functools.cached_property
    def model(self) -> HumanoidModel:
        from rwsdk.embodiments.humanoid.model import build_model
        from rwsdk.errors import RwsdkError
        from rwsdk.kinematics.loading import typed_frame_clash

        path, package_dirs = resolve(self.spec.model)
        try:
            return build_model(self.spec, path, package_dirs)
        except ValueError as exc:  # Pinocchio's ambiguous frame (a link and a joint share a name): typed, named
            typed = None if isinstance(exc, RwsdkError) else typed_frame_clash(exc, path)
            if typed is None:
                raise
            raise typed from exc

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Actuated joints then the 7 floating-base columns: the columns of a trajectory's q."""
        return self.model.joints + BASE_COLUMNS

    def info(self) -> dict[str, Any]:
        s = self.spec
        version = installed_version(s.model)  # None when not installed: listed all the same
        return {
            "id": s.id, "name": s.name, "kind": "humanoid", "maker": s.maker, "dof": s.dof, "licence": s.licence,
            "tags": list(s.tags), "model": {**dataclasses.asdict(s.model), "wheel_version": version},
            "capabilities": sorted(self.capabilities),
            "base_frame": s.base_frame, "feet": [f.frame for f in s.feet], "base_columns": list(BASE_COLUMNS),
            "body_map": {
                p.human: {"link": p.link, "offset": p.offset.tolist(), "parent": p.parent, "weight": p.weight}
                for p in s.body_map
            },
            "retarget": dict(s.retarget), "spec": str(s.spec_path),
            "hands": {side: f"{ref.rpartition(':')[2]}-{side}" for side, ref in s.hands.items()},
        }  # fmt: skip

    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) of the actuated columns (the first ``dof`` columns of q)."""
        return self.model.lower.copy(), self.model.upper.copy()

    def posed_model(self, trajectory: RobotTrajectory) -> Any:
        """The model file posed by ``trajectory``: root body poses, joint values and the world positions of the
        base, torso and foot links by Pinocchio (:class:`rwsdk.kinematics.posed.PosedModel`), for a simulator's
        kinematic replay.

        Raises:
            ValidationError: the trajectory is not this humanoid's (columns).
        """
        import pinocchio as pin
        from scipy.spatial.transform import Rotation

        from rwsdk.embodiments.humanoid.model import configurations
        from rwsdk.kinematics.posed import PosedModel

        if tuple(trajectory.joint_names) != self.joint_names:
            raise ValidationError(
                f"{self.name}.posed_model(trajectory of {trajectory.embodiment!r})", f"{self.name} columns", "other columns"
            )
        hm = self.model
        qs = configurations(hm, np.asarray(trajectory.q, float))
        roots = np.tile(np.eye(4), (len(qs), 1, 1))
        roots[:, :3, :3] = Rotation.from_quat(qs[:, 3:7]).as_matrix()  # Pinocchio's (x, y, z, w)
        roots[:, :3, 3] = qs[:, :3]
        names = dict.fromkeys([self.spec.base_frame, self.spec.torso_frame, *(f.frame for f in self.spec.feet)])
        ids = [hm.model.getFrameId(n) for n in names]
        links = {n: np.empty((len(qs), 3)) for n in names}
        for k, q in enumerate(qs):
            pin.framesForwardKinematics(hm.model, hm.data, q)
            for n, i in zip(names, ids, strict=True):
                links[n][k] = hm.data.oMf[i].translation
        path, package_dirs = resolve(self.spec.model)
        joints = {name: qs[:, 7 + i] for i, name in enumerate(hm.joints)}
        return PosedModel(self.name, Path(path), self.spec.model.format, tuple(package_dirs), roots, joints, links)

    def conformance_kinematics(self) -> Any:
        """The ``frame_kinematics`` adapter the conformance suite checks
        (:mod:`rwsdk.embodiments.humanoid.conformance_kinematics`)."""
        from rwsdk.embodiments.humanoid.conformance_kinematics import HumanoidFrameKinematics

        return HumanoidFrameKinematics(self)

    def solver_weights(self, **overrides: float):
        """The spec's IK weights (``[retarget]``) with ``overrides`` (same key names) applied."""
        from rwsdk.embodiments.humanoid.solver import SolverWeights

        merged = {**self.spec.retarget, **overrides}
        bad = sorted(set(merged) - set(_WEIGHTS))
        if bad:
            raise ValidationError(f"{self.name}.retarget options", f"keys among {', '.join(_WEIGHTS)}", repr(bad))
        kw: dict[str, Any] = {_WEIGHTS[k]: v for k, v in merged.items()}
        if "max_iters" in kw:
            kw["max_iters"] = int(kw["max_iters"])
        if not isinstance(kw.get("velocity_limits", True), bool):
            raise ValidationError(f"{self.name}.retarget velocity_limits", "True or False", repr(kw["velocity_limits"]))
        return SolverWeights(**kw)

    def retarget_keypoints(
        self, keypoints: np.ndarray, timestamps: np.ndarray, *, hand: str = "right", **options: Any
    ) -> RobotTrajectory:
        """Retarget canonical human keypoints (T, K, 3) [m], z up, in ``spec.body_map`` order (hand columns: standing posture)."""
        return self._with_hands(self._solve_keypoints(keypoints, timestamps, hand=hand, **options)[0], None)

    def _solve_keypoints(
        self, keypoints: np.ndarray, timestamps: np.ndarray, *, hand: str, demo: HOIDemo | None = None, **options: Any
    ) -> tuple[RobotTrajectory, tuple]:
        """The body solve; with a ``demo`` that has objects, their interaction with the hands is solved too and the
        trajectory carries them (options ``interaction`` (default True), ``object_scale``, ``contact_on``,
        ``contact_off``, ``contact_min_frames``: :func:`rwsdk.embodiments.humanoid.objects.build_interactions`).
        Returns the trajectory and the solve's object interactions."""
        from rwsdk.embodiments.humanoid.objects import INTERACTION_OPTIONS, object_tracks_for
        from rwsdk.embodiments.humanoid.pipeline import solve_sequence

        contact_opts = {k: options.pop(k) for k in ("height", "speed", "min_frames", "foot_contacts") if k in options}
        inter_opts = {k: options.pop(k) for k in INTERACTION_OPTIONS if k in options}
        use = inter_opts.pop("interaction", True)
        if not isinstance(use, bool):
            raise ValidationError(f"{self.name}.retarget interaction", "True or False", repr(use))
        objects = tuple(demo.objects) if demo is not None and use else ()
        body = None if demo is None else demo.body
        res = solve_sequence(self.spec, self.body_model, np.asarray(keypoints, float), np.asarray(timestamps, float),
                             self.solver_weights(**options), self.self_spheres, objects=objects, body=body,
                             interaction_options=inter_opts, object_points=self._finger_points,
                             free_joints=self._free_fingers, **contact_opts)  # fmt: skip
        traj = self._trajectory(res, np.asarray(timestamps, float), hand, human_pelvis=np.asarray(keypoints, float)[:, 0])
        if demo is not None and demo.objects:
            traj = dataclasses.replace(traj, objects=object_tracks_for(demo, traj, res.interactions))
        return traj, res.interactions

    def retarget(
        self, demo: CanonicalActions | HOIDemo, *, hand: str = "right", ik_backend: str = "builtin", **options: Any
    ) -> RobotTrajectory:
        """Retarget a canonical demo with a body track (see the module docstring); a demo without one goes to
        :meth:`retarget_upper_body`. With a ``[hands]`` table the finger columns come from the hand
        retargeting (:mod:`rwsdk.embodiments.humanoid.hands`; option ``hand_objective``, default ``"vector"``)."""
        from rwsdk.actions import CanonicalActions
        from rwsdk.core.demo import HOIDemo
        from rwsdk.embodiments.humanoid.sources import body_keypoints

        if not isinstance(demo, (HOIDemo, CanonicalActions)):
            raise ValidationError(
                f"{self.name}.retarget(demo)", "rwsdk.CanonicalActions or an rwsdk.HOIDemo", type(demo).__name__
            )
        demo = CanonicalActions.of(demo).demo  # the body targets, hands and objects: no estimator needed
        if demo.frame != "canonical":
            raise FrameMismatchError("canonical", demo.frame, f"{self.name}.retarget (call rwsdk.canonicalize(demo) first)")
        if ik_backend != "builtin":
            raise ValidationError(
                f"{self.name}.retarget.ik_backend", "'builtin' (the whole-body floating-base solver)", repr(ik_backend)
            )
        if hand not in ("left", "right"):
            raise ValidationError(f"{self.name}.retarget.hand", "'left' or 'right'", repr(hand))
        if demo.body is None:
            return self.retarget_upper_body(demo, hand=hand, **options)
        kp = body_keypoints(demo.body, tuple(p.human for p in self.spec.body_map))
        if not demo.body.valid.all():
            raise ValidationError(
                f"{self.name}.retarget demo.body.valid", "every frame valid", f"{int((~demo.body.valid).sum())} invalid"
            )
        objective = options.pop("hand_objective", "vector")
        grip = options.pop("grip", True)
        if not isinstance(grip, bool):
            raise ValidationError(f"{self.name}.retarget grip", "True or False", repr(grip))
        traj, interactions = self._solve_keypoints(kp, demo.body.timestamps, hand=hand, demo=demo, **options)
        traj = self._with_hands(traj, demo, objective, interactions, grip)
        return traj if traj.objects else self._with_objects(traj, demo)

    def retarget_upper_body(self, demo: HOIDemo, *, hand: str = "right", **options: Any) -> RobotTrajectory:
        """Retarget a canonical hands-only demo: standing robot, wrist targets (:mod:`rwsdk.embodiments.humanoid.upper_body`)."""
        from rwsdk.embodiments.humanoid.pipeline import solve_targets
        from rwsdk.embodiments.humanoid.upper_body import upper_body_targets

        place = {k: options.pop(k) for k in ("floor_z", "stand_off") if k in options}
        objective = options.pop("hand_objective", "vector")
        targets, w, active = upper_body_targets(self.spec, self.model, demo, **place)
        ts = np.asarray(demo.timestamps, float)
        res = solve_targets(self.spec, self.body_model, targets, w, ts, self.solver_weights(**options), {}, use_torso=False,
                            spheres=self.self_spheres)  # fmt: skip
        traj = self._trajectory(res, ts, hand, active)
        traj.metadata["mode"] = "upper_body"
        return self._with_objects(self._with_hands(traj, demo, objective), demo)

    def _with_objects(self, traj: RobotTrajectory, demo: HOIDemo) -> RobotTrajectory:
        """``traj`` carrying the demo's objects (:func:`rwsdk.embodiments.humanoid.objects.object_tracks_for`)."""
        from rwsdk.embodiments.humanoid.objects import object_tracks_for

        return dataclasses.replace(traj, objects=object_tracks_for(demo, traj))

    @functools.cached_property
    def hands(self):
        """``{side: HandColumns}`` of the spec's ``[hands]`` table ({} without one;
        :func:`rwsdk.embodiments.humanoid.hands.resolve_hands`)."""
        from rwsdk.embodiments.humanoid.hands import resolve_hands

        return resolve_hands(self.spec, self.model)

    @functools.cached_property
    def _finger_points(self) -> tuple[tuple[int, np.ndarray, float, int], ...]:
        """Every ``[hands]`` spec point as (frame id, offset, radius, side): the body solve keeps them out of objects
        too and pulls the fingertips (side 0 left / 1 right; -1 for the other points) onto the surface while that
        hand is in contact."""
        from rwsdk.embodiments.humanoid.interaction import SIDES

        m = self.model.model
        return tuple(
            (m.getFrameId(p.frame), np.asarray(p.xyz, float), float(p.radius), SIDES.index(side) if p.is_tip else -1)
            for side, hc in self.hands.items()
            for p in hc.embodiment.side_spec.points
        )

    @functools.cached_property
    def _free_fingers(self) -> tuple:
        """``(side, columns, lower, upper)`` per ``[hands]`` side: the finger joints the body solve moves within
        their limits while that hand is in contact (:func:`rwsdk.embodiments.humanoid.pipeline.solve_targets`)."""
        from rwsdk.embodiments.humanoid.interaction import SIDES

        hm = self.model
        return tuple((SIDES.index(s), hc.columns, hm.lower[hc.columns], hm.upper[hc.columns]) for s, hc in self.hands.items())

    @functools.cached_property
    def body_model(self) -> HumanoidModel:
        """:attr:`model` as the body solve sees it: the ``[hands]`` joints held at the standing posture (their
        bounds pinned there), so the arms avoid self-collision with the hands as posed; :attr:`model` itself."""
        from rwsdk.embodiments.humanoid.hands import pinned_hands

        return pinned_hands(self.model, self.hands) if self.spec.hands else self.model

    def _with_hands(
        self,
        traj: RobotTrajectory,
        demo: HOIDemo | None,
        objective: str = "vector",
        interactions: tuple = (),
        grip: bool = True,
    ) -> RobotTrajectory:
        """``traj`` with its hand columns filled (:func:`rwsdk.embodiments.humanoid.hands.fill_hands`) and, with
        ``grip``, on the contact frames the fingers as the body solve closed them on the objects
        (:func:`rwsdk.embodiments.humanoid.grip.close_fingers`; ``meta[side]["grip"]``); the interaction metrics gain
        the deepest finger point of the returned fingers (``finger_penetration_max_m``, ``max_penetration_all_m``);
        unchanged without ``[hands]``."""
        if not self.spec.hands:
            return traj
        from rwsdk.embodiments.humanoid.grip import close_fingers
        from rwsdk.embodiments.humanoid.hands import fill_hands
        from rwsdk.embodiments.humanoid.model import configurations

        hm = self.model
        out, meta = fill_hands(traj, self.hands, hm, demo, objective)
        if grip and any(o.geometry is not None for o in interactions):
            closed, closing = close_fingers(
                hm, configurations(hm, out.q), self.hands, interactions, out.timestamps, configurations(hm, traj.q)
            )
            q = out.q.copy()
            q[:, : hm.dof] = closed[:, 7:]
            out = dataclasses.replace(out, q=q)
            for side, g in closing.items():
                meta[side]["grip"] = g
        qj = out.q[:, : hm.dof]
        limit = ((qj < hm.lower - 1e-9) | (qj > hm.upper + 1e-9)).any(axis=1)
        collide = self._self_collisions(configurations(hm, out.q))
        metrics = {**out.metadata["humanoid_metrics"], "self_collision_frames": None if collide is None else int(collide.sum())}
        if "interaction" in metrics:  # every finger point counted too, on the final joints (the fingers as returned)
            from rwsdk.embodiments.humanoid.metrics import points_penetration

            fingers = points_penetration(hm, configurations(hm, out.q), interactions, self._finger_points)
            metrics["interaction"] = {
                name: {**m, "finger_penetration_max_m": fingers.get(name),
                       "max_penetration_all_m": max(m["max_penetration_m"], fingers.get(name) or 0.0)}
                for name, m in metrics["interaction"].items()
            }  # fmt: skip
        metadata = {**out.metadata, "hands": meta, "humanoid_metrics": metrics}
        return dataclasses.replace(out, limit_violation=limit, self_collision=collide, metadata=metadata)

    def _trajectory(
        self,
        res: SequenceResult,
        timestamps: np.ndarray,
        hand: str,
        active: np.ndarray | None = None,
        human_pelvis: np.ndarray | None = None,
    ) -> RobotTrajectory:
        import pinocchio as pin

        from rwsdk.embodiments.humanoid.metrics import humanoid_metrics, interaction_metrics
        from rwsdk.embodiments.humanoid.model import base_columns

        hm, spec = self.model, self.spec
        if active is None:
            active = np.array([p.weight > 0 for p in spec.body_map])
        metrics, per_frame = humanoid_metrics(
            hm, res.qs, res.targets.points, active, res.targets.contact, timestamps, res.targets.floor
        )
        if res.interactions and human_pelvis is not None:
            names = [p.human for p in spec.body_map]
            arm = tuple(i for i, n in enumerate(names) if n in ("left_wrist", "right_wrist", "left_elbow", "right_elbow"))
            metrics["interaction"] = interaction_metrics(hm, res.qs, res.interactions, arm, human_pelvis)
        wrist = hm.point_ids[[p.human for p in spec.body_map].index(f"{hand}_wrist")]
        ee, rot = np.empty((len(res.qs), 4, 4)), np.empty(len(res.qs))
        for t, q in enumerate(res.qs):
            pin.framesForwardKinematics(hm.model, hm.data, q)
            ee[t] = hm.data.oMf[wrist].homogeneous
            rot[t] = rotation_angle(res.targets.base_rot[t].T @ hm.data.oMf[hm.base_id].rotation)
        base = base_columns(hm, res.qs)
        limit = ((res.qs[:, 7:] < hm.lower - 1e-9) | (res.qs[:, 7:] > hm.upper + 1e-9)).any(axis=1)
        collide = self._self_collisions(res.qs)
        metrics["self_collision_frames"] = None if collide is None else int(collide.sum())
        return RobotTrajectory(
            embodiment=self.name, joint_names=self.joint_names, timestamps=timestamps, q=np.hstack([res.qs[:, 7:], base]),
            ee_poses=ee, self_collision=collide, pos_residual=per_frame, rot_residual=rot, converged=per_frame < 0.05,
            limit_violation=limit,
            metadata={
                "backend": "builtin", "solver_ms_per_frame": 1e3 * res.seconds / len(res.qs), "iterations": res.iterations,
                "humanoid_metrics": metrics, "scales": res.scales, "hand": hand, "base_columns": list(BASE_COLUMNS),
                "contact": res.targets.contact.tolist(), "floor_z": res.targets.floor,
                "model_source": spec.model.label, "model_format": spec.model.format,
            },
        )  # fmt: skip

    @functools.cached_property
    def collision_geometry(self):
        """The self-collision geometry (:mod:`rwsdk.embodiments.humanoid.collision`), or None when the model has none."""
        from rwsdk.embodiments.humanoid.collision import collision_model
        from rwsdk.embodiments.model_source import model_root

        path, package_dirs = resolve(self.spec.model)
        srdf = None if self.spec.collision_srdf is None else model_root(self.spec.model) / self.spec.collision_srdf
        return collision_model(self.model, path, package_dirs, self.spec.model.format, srdf)

    @functools.cached_property
    def self_spheres(self):
        """Sphere proxies of the collision geometry the IK keeps apart (:mod:`rwsdk.embodiments.humanoid.spheres`),
        or None when the model has no collision geometry (self-collision then only checked, not avoided)."""
        from rwsdk.embodiments.humanoid.spheres import self_spheres

        geometry = self.collision_geometry
        return None if geometry is None else self_spheres(self.model, geometry)

    def _self_collisions(self, qs: np.ndarray) -> np.ndarray | None:
        """(T,) self-collision flags of configurations (T, nq) by coal on the model's own geometry, None without it."""
        from rwsdk.embodiments.humanoid.collision import self_collision_frames

        geometry = self.collision_geometry
        return None if geometry is None else self_collision_frames(self.model, geometry, qs)

    def __repr__(self) -> str:
        return f"HumanoidEmbodiment({self.name!r}, {self.spec.model.label})"
