"""The generic dexterous-hand embodiment, built from one side of a hand spec."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.actions import CanonicalActions
from rwsdk.core.demo import HOIDemo
from rwsdk.core.trajectory import RobotTrajectory
from rwsdk.embodiments.hand.contact_solve import ContactOptions, contact_metrics, solve_with_contact
from rwsdk.embodiments.hand.model import HandKinematics, load_kinematics
from rwsdk.embodiments.hand.objectives import OBJECTIVES, Terms, build_terms, human_in_palm, penetration_pairs
from rwsdk.embodiments.hand.palm_base import PalmFreedom
from rwsdk.embodiments.hand.spec import HandSpec, SideSpec
from rwsdk.embodiments.hand.trajectory import hand_trajectory
from rwsdk.embodiments.hand.wrist import in_wrist_frame, wrist_frames
from rwsdk.embodiments.model_source import installed_version
from rwsdk.embodiments.robot_dir import RobotDirectoryEmbodiment
from rwsdk.embodiments.spec import load_spec
from rwsdk.errors import BackendUnavailableError, MissingDependencyError, RwsdkError, ValidationError

WRIST_MODES = ("floating", "fixed")


@dataclass(frozen=True)
class KeypointSolve:
    """Result of :meth:`HandEmbodiment.solve_keypoints`: q (T, n), tips reached / asked (T, F, 3) [m] palm frame."""

    q: NDArray[np.float64]
    cost: NDArray[np.float64]
    iterations: NDArray[np.int64]
    converged: NDArray[np.bool_]
    tips: NDArray[np.float64]
    tip_targets: NDArray[np.float64]
    base: NDArray[np.float64] | None = None  # (T, 4, 4) movable-palm displacement (palm frame), None: palm fixed
    points: NDArray[np.float64] | None = None  # (T, P, 3) [m] every spec point reached, palm frame (displacement in)


class HandEmbodiment(RobotDirectoryEmbodiment):
    """One side (``right`` / ``left``) of a hand directory; ``name`` = ``<id>-<side>``."""

    # optional abilities, declared (rwsdk.plugins.protocols.Embodiment); info() lists them
    capabilities = frozenset({"frame_kinematics", "joint_limits", "posed_model"})

    consumes = frozenset({"hand_keypoints", "objects"})  # what rwsdk.canonical_actions must make for it (rwsdk.actions)

    def __init__(self, spec: HandSpec, side: str):
        if side not in spec.sides:
            raise ValidationError("side", f"one of {sorted(spec.sides)} ({spec.spec_path})", repr(side))
        self.spec = spec
        self.side = side
        self.side_spec: SideSpec = spec.sides[side]
        self.name = f"{spec.id}-{side}"

    def __getstate__(self) -> dict[str, Any]:
        """Picklable: the Pinocchio model (MJCF-built ones do not serialise) is rebuilt on first use."""
        return {k: v for k, v in self.__dict__.items() if k != "kinematics"}

    @classmethod
    def from_directory(cls, directory: Path, side: str) -> HandEmbodiment:
        return cls(load_spec(Path(directory), "hand"), side)

    @functools.cached_property
    def kinematics(self) -> HandKinematics:
        """The flattened model (loaded on first use).

        Raises:
            FileFormatError: also when a link and a joint of the model share a name (Pinocchio's ambiguous frame).
        """
        from rwsdk.kinematics.loading import typed_frame_clash

        try:
            return load_kinematics(self.side_spec)
        except ValueError as exc:
            typed = None if isinstance(exc, RwsdkError) else typed_frame_clash(exc, self.side_spec.model.path)
            if typed is None:
                raise
            raise typed from exc

    @property
    def tip_indices(self) -> list[int]:
        return [i for i, p in enumerate(self.side_spec.points) if p.is_tip]

    def info(self) -> dict[str, Any]:
        """Plain metadata (no model loading): id, kind, maker, dof, licence, tags, side, model, fingers, scaling."""
        s, sd = self.spec, self.side_spec
        version = installed_version(sd.model)  # None when not installed: listed all the same
        try:
            dof: int | None = len(self.kinematics.names)
        except MissingDependencyError:  # model wheel not installed: still list the hand
            dof = None
        return {
            "id": self.name,
            "name": f"{s.name} ({self.side})",
            "kind": "hand",
            "maker": s.maker,
            "dof": dof,
            "licence": s.licence,
            "tags": sorted({*s.tags, "hand", self.side}),
            "capabilities": sorted(self.capabilities),
            "side": self.side,
            "model": {
                "wheel": sd.model.wheel,
                "version": version,
                "path": sd.model.path,
                "format": sd.model.format,
                "upstream": sd.model.upstream,
                "licence": sd.model.licence,
            },
            "spec": str(s.spec_path),
            "palm_frame": sd.palm_frame,
            "fingers": {p.finger: {"keypoint": p.keypoint, "frame": p.frame} for p in sd.tips},
            "human_fingers_unused": [f for f in ("thumb", "index", "middle", "ring", "pinky") if f not in s.fingers],
            "mimic": [m.__dict__ for m in sd.mimic],
            "scaling": s.scaling,
            "objectives": list(OBJECTIVES),
        }

    def joint_limits(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(lower, upper) [rad] of the trajectory columns (the independent joints)."""
        k = self.kinematics
        return k.lower.copy(), k.upper.copy()

    def conformance_kinematics(self) -> Any:
        """The ``frame_kinematics`` adapter the conformance suite checks
        (:mod:`rwsdk.embodiments.hand.conformance_kinematics`)."""
        from rwsdk.embodiments.hand.conformance_kinematics import HandFrameKinematics

        return HandFrameKinematics(self)

    def posed_model(self, trajectory: RobotTrajectory) -> Any:
        """The model file posed by ``trajectory`` (palm poses ``ee_poses`` and finger joints) for a simulator's
        kinematic replay (:class:`rwsdk.kinematics.posed.PosedModel`): the top body's pose, every joint of the file
        (mimic joints by their rule, locked joints at their value) and the world positions of the fingers' last
        links by Pinocchio.

        Raises:
            ValidationError: the trajectory is not this hand's, or has no palm poses.
        """
        import pinocchio as pin

        from rwsdk.embodiments.model_source import resolve
        from rwsdk.kinematics.posed import PosedModel

        k, sd = self.kinematics, self.side_spec
        where = f"{self.name}.posed_model(trajectory of {trajectory.embodiment!r})"
        if tuple(trajectory.joint_names) != tuple(k.names):
            raise ValidationError(where, f"{self.name} columns", "other columns")
        if trajectory.ee_poses is None:
            raise ValidationError(where, "palm poses (trajectory.ee_poses)", "none")
        model, data = k.model, k.model.createData()
        top = next(
            i for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY and f.parentJoint == 0 and f.name != "universe"
        )
        parents = {model.parents[j] for j in range(1, model.njoints)}
        leaves = [j for j in range(1, model.njoints) if j not in parents]
        tips = [
            next(i for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY and f.parentJoint == j) for j in leaves
        ]
        full = k.full(np.asarray(trajectory.q, float))
        n = len(full)
        roots = np.empty((n, 4, 4))
        links = {model.frames[i].name: np.empty((n, 3)) for i in tips}
        for t, qf in enumerate(full):
            pin.framesForwardKinematics(model, data, qf)
            world = np.asarray(trajectory.ee_poses[t]) @ np.linalg.inv(data.oMf[k.palm_frame].homogeneous)
            roots[t] = world @ data.oMf[top].homogeneous
            for i in tips:
                links[model.frames[i].name][t] = world[:3, :3] @ data.oMf[i].translation + world[:3, 3]
        joints = {name: full[:, j] for j, name in enumerate(k.joint_names)}
        joints |= {name: np.full(n, float(value)) for name, value in sd.locked.items()}
        path, package_dirs = resolve(sd.model)
        if sd.assemble is not None:
            from rwsdk.embodiments.hand.mjcf_assemble import assemble

            path = assemble(path, sd.assemble)
        return PosedModel(self.name, Path(path), sd.model.format, tuple(package_dirs), roots, joints, links)

    def rest_pose(self) -> NDArray[np.float64]:
        """(n,) open hand: zero clipped into the limits; the initial guess and posture reference."""
        lo, hi = self.joint_limits()
        return np.clip(np.zeros(len(lo)), lo, hi)

    def points(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Spec points (T, P, 3) [m] in the palm frame for joints ``q`` (T, n), by Pinocchio FK."""
        import pinocchio as pin

        k = self.kinematics
        data = k.model.createData()
        out = np.empty((len(q), len(self.side_spec.points), 3))
        palm = k.model.frames[k.palm_frame].placement.inverse()
        ids = [k.model.getFrameId(p.frame) for p in self.side_spec.points]
        for t, qf in enumerate(k.full(np.atleast_2d(q))):
            pin.framesForwardKinematics(k.model, data, qf)
            for i, (fid, p) in enumerate(zip(ids, self.side_spec.points, strict=True)):
                out[t, i] = palm.act(data.oMf[fid].act(p.xyz))
        return out

    def solve_keypoints(
        self,
        local: NDArray[np.float64],
        valid: NDArray[np.bool_] | None = None,
        *,
        objective: str = "vector",
        scaling: float | None = None,
        max_iter: int = 30,
        tol: float = 1e-6,
        penetration: bool = True,
        restart_error: float = 0.03,
        extra_terms: tuple | None = None,
        half_space_terms: tuple | None = None,
        q_init: NDArray[np.float64] | None = None,
        palm: PalmFreedom | None = None,
        palm_weights: NDArray[np.float64] | None = None,
        **weights: float,
    ) -> KeypointSolve:
        """Retarget wrist-frame keypoints ``local`` (T, 21, 3) [m] (the core of :meth:`retarget`).

        ``weights`` override the spec's ``[retarget]`` values (temporal_weight, posture_weight,
        intermediate_weight, penetration_weight) and pass pinch_threshold / pinch_weight to dexpilot.
        A frame whose cost exceeds that of every term off by ``restart_error`` [m] is re-solved from two
        other seeds (see :func:`rwsdk.embodiments.hand.lm.solve_sequence`); ``inf`` disables it.
        ``palm``: let the palm move within these bounds (:mod:`rwsdk.embodiments.hand.palm_base`); ``q_init`` then
        holds the joints only. ``tips`` include the displacement, ``base`` holds it. ``palm_weights`` (T, 6): per-frame
        posture weights of the palm coordinates (default: the PalmFreedom's on every frame).
        """
        from rwsdk.embodiments.hand.lm import points_with_base, solve_sequence

        k, sd = self.kinematics, self.side_spec
        w = {**self.spec.retarget, **weights}
        s = self.spec.scaling if scaling is None else float(scaling)
        valid = (
            np.isfinite(local).all(axis=(1, 2))
            if valid is None
            else np.asarray(valid, bool) & np.isfinite(local).all(axis=(1, 2))
        )
        safe = np.where(valid[:, None, None], local, 0.0)
        extra = {x: w[x] for x in ("pinch_threshold", "pinch_weight") if x in w}
        terms = build_terms(sd, safe, s, objective, intermediate_weight=w["intermediate_weight"], **extra)
        if extra_terms is not None:  # (pa (K2,), pb (K2,), targets (T, K2, 3), weights (T, K2)), e.g. contact targets
            terms = Terms(
                *(
                    np.concatenate([a, b], axis=-2 if a.ndim == 3 else -1)
                    for a, b in zip(terms.astuple(), extra_terms, strict=True)
                )
            )
        ca, cb, cd = penetration_pairs(sd)
        w_c = w["penetration_weight"] if penetration else 0.0
        q0 = self.rest_pose() if q_init is None else np.asarray(q_init, float)
        q_rest, lower, upper = self.rest_pose(), k.lower, k.upper
        center = np.ascontiguousarray(sd.wrist[:3, 3], dtype=float)
        wb, wbt = np.zeros((len(local), 0)), np.zeros(0)
        if palm is not None:
            b_lo, b_hi, wb1, wbt = palm.arrays()
            wb = np.broadcast_to(wb1, (len(local), 6)) if palm_weights is None else palm_weights
            wb = np.ascontiguousarray(wb, dtype=float)
            q0, q_rest = np.concatenate([q0, np.zeros(6)]), np.concatenate([q_rest, np.zeros(6)])
            lower, upper = np.concatenate([lower, b_lo]), np.concatenate([upper, b_hi])
        Q, cost, iters, conv = solve_sequence(
            q0,
            q_rest,
            lower,
            upper,
            k.A,
            k.b,
            k.parents,
            k.placements,
            k.axes,
            k.ancestors,
            k.point_joint,
            k.point_local,
            terms.pa,
            terms.pb,
            terms.targets,
            terms.weights,
            valid,
            ca,
            cb,
            cd,
            float(w["temporal_weight"]),
            float(w["posture_weight"]),
            float(w_c),
            int(max_iter),
            float(tol),
            float(restart_error) ** 2 * float(terms.weights.max(initial=0.0)) * len(terms.pa),
            *(
                half_space_terms
                or (np.zeros(0, np.int64), np.zeros((len(local), 0, 3)), np.zeros((len(local), 0, 3)), np.zeros((len(local), 0)))
            ),
            center,
            wb,
            wbt,
        )
        tips = np.array(
            [points_with_base(q, center, k.A, k.b, k.parents, k.placements, k.axes, k.point_joint, k.point_local) for q in Q]
        )
        tip_idx = self.tip_indices
        h = human_in_palm(sd, safe, s)
        tgt = h[:, [sd.points[i].keypoint for i in tip_idx]]
        base = None
        if palm is not None:
            from rwsdk.embodiments.hand.palm_base import base_matrix

            base = np.array([base_matrix(qb, center) for qb in Q[:, k.n :]])
            Q = np.ascontiguousarray(Q[:, : k.n])
        return KeypointSolve(Q, cost, iters, conv & valid, tips[:, tip_idx], tgt, base, tips)

    def retarget(
        self,
        demo: CanonicalActions | HOIDemo,
        *,
        hand: str = "right",
        objective: str = "vector",
        ik_backend: str = "builtin",
        wrist: str = "floating",
        **options: Any,
    ) -> RobotTrajectory:
        """Joint trajectory of this hand following ``demo``'s ``hand`` (any frame: wrist frames come from the keypoints).

        Args:
            hand: the human hand to follow; must equal this embodiment's side.
            objective: ``"vector"``, ``"position"`` or ``"dexpilot"``.
            wrist: ``"floating"``: ``ee_poses`` = the palm frame in the demo's frame at every frame;
                ``"fixed"``: ``ee_poses`` = the palm frame in the human wrist frame (constant).
            options: see :meth:`solve_keypoints` (scaling, max_iter, tol, penetration, weights), and
                ``contact`` (``"auto"``: on when an object of the demo has a mesh; True; False) for contact-aware
                retargeting on the demo's object meshes
                (:mod:`rwsdk.embodiments.hand.contact_solve`) with ``contact_threshold`` [m] (0.010: a human tip enters
                contact below it), ``contact_release`` [m] (0.015: and leaves above it), ``contact_weight`` (50),
                ``contact_passes`` (8: at most that many cutting-plane passes of object half-spaces at the reached tips) and
                ``contact_palm`` (True: the palm may move, bounded, on contact frames; False; or a
                :class:`~rwsdk.embodiments.hand.palm_base.PalmFreedom` / dict of its fields).

        Raises:
            ValidationError: not an HOIDemo, side mismatch, missing hand, unknown objective or wrist mode.
            BackendUnavailableError: ``ik_backend`` is not ``"builtin"``.
        """
        if not isinstance(demo, (HOIDemo, CanonicalActions)):
            raise ValidationError(
                f"{self.name}.retarget(demo)", "rwsdk.CanonicalActions or an rwsdk.HOIDemo", type(demo).__name__
            )
        demo = CanonicalActions.of(demo).demo  # the hand keypoints and objects: no estimator needed
        if hand != self.side:
            raise ValidationError("hand", f"{self.side!r} (the side of embodiment {self.name})", repr(hand))
        if ik_backend != "builtin":
            raise BackendUnavailableError(ik_backend, "rwsdk-hands retargets with its own multi-fingertip solver", ["builtin"])
        if wrist not in WRIST_MODES:
            raise ValidationError("wrist", f"one of {', '.join(WRIST_MODES)}", repr(wrist))
        if objective not in OBJECTIVES:
            raise ValidationError("objective", f"one of {', '.join(OBJECTIVES)}", repr(objective))
        track = next((h for h in demo.hands if h.side == hand), None)
        if track is None:
            raise ValidationError("demo.hands", f"a {hand} hand track", f"sides {[h.side for h in demo.hands]}")
        valid = track.complete
        kp = np.where(valid[:, None, None], track.keypoints, np.nan)
        frames = wrist_frames(kp, self.side)
        valid &= np.isfinite(frames).all(axis=(1, 2))
        contact = options.pop("contact", "auto")
        if contact not in (True, False, "auto"):
            raise ValidationError("contact", "True, False or 'auto'", repr(contact))
        if contact == "auto":  # on where the demo gives an object mesh: the pipeline's hands and composites get it
            contact = any(o.mesh is not None for o in demo.objects)
        copt = ContactOptions.pop(options)
        local = in_wrist_frame(kp, frames)
        if not contact:
            res = self.solve_keypoints(local, valid, objective=objective, **options)
            return hand_trajectory(self, track.timestamps, res, frames, valid, objective, wrist, options)
        res, ct, surfaces = solve_with_contact(self, demo, kp, local, frames, valid, objective, copt, options)
        extra = {"contact_on_m": copt.on, "contact_off_m": copt.off} | contact_metrics(self, res, frames, valid, ct, surfaces)
        return hand_trajectory(self, track.timestamps, res, frames, valid, objective, wrist, options, extra)
