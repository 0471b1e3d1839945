"""ArmEmbodiment: one generic arm + parallel-gripper embodiment built from a robot directory's spec.

Retargeting maps a :class:`rwsdk.GraspAction` (canonical frame; z = approach axis towards the object,
y = finger closing axis) to joint trajectories: the TCP targets are the grasp poses themselves, because
each spec's ``[tcp]`` rotation already gives the robot's TCP that convention (5-DoF arms declaring
``[kinematics].orientation = "pan_plane"`` get the grasp orientations projected onto the ones they can
realise, :mod:`rwsdk.embodiments.arm.pan_plane`); the model is placed at the
spec's base pose, so FK is in the canonical frame. Invalid grasp frames hold the previous solution and
are flagged not converged with NaN residuals. Hand-derived gripper poses are smoothed before IK
(:mod:`rwsdk.core.smoothing`, on in :meth:`ArmEmbodiment.retarget`), and a symmetric gripper may take its targets
half-turned about the approach axis where that reaches more frames (:meth:`ArmEmbodiment._solve`).
"""

from __future__ import annotations

import dataclasses
import functools
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rwsdk.actions import CanonicalActions
from rwsdk.core.grasp import GraspAction
from rwsdk.core.smoothing import PoseFilter, smooth_grasp
from rwsdk.core.trajectory import RobotTrajectory
from rwsdk.embodiments.arm.anchored import anchor_alternatives, choose_anchor, solve_anchored
from rwsdk.embodiments.arm.holds import hold_indices
from rwsdk.embodiments.arm.pan_plane import PanPlane, pan_plane_geometry, project_targets
from rwsdk.embodiments.arm.placement import choose_yaw, key_frames, yaw_pose
from rwsdk.embodiments.arm.retime import RetimeOptions
from rwsdk.embodiments.arm.retime_solve import retime_solve
from rwsdk.embodiments.arm.spec import ArmSpec
from rwsdk.embodiments.model_source import installed_version, resolve
from rwsdk.embodiments.robot_dir import RobotDirectoryEmbodiment
from rwsdk.embodiments.spec import load_spec
from rwsdk.errors import FrameMismatchError, ValidationError

if TYPE_CHECKING:
    from rwsdk.ik import IKOptions
    from rwsdk.kinematics import RobotModel

HOLDING = 0.95  # closure from which the gripper holds the object (the simulator's grasp threshold)
HALF_TURN_Z = np.diag([-1.0, -1.0, 1.0, 1.0])  # a pose turned by pi about its own z axis: T @ HALF_TURN_Z
DEFAULT_FILTER = PoseFilter()  # SE(3) Savitzky-Golay of the gripper targets before IK (docs/embodiments/arms.md)
BRANCHES = 16  # at most this many other IK branches at the anchor are solved where self-collisions remain
SEARCHES = 3  # at most this many branch searches in one retarget call (the retimer re-solves reuse the winner)
_IK_FIELDS = ("pos_weight", "rot_weight", "posture_weight", "smooth_weight", "pos_tol", "rot_tol", "max_iters", "seeds")


class ArmEmbodiment(RobotDirectoryEmbodiment):
    """An arm with a parallel gripper, from ``spec``; the robot model loads on first use of :attr:`model`."""

    # optional abilities, declared (rwsdk.plugins.protocols.Embodiment); info() lists them
    capabilities = frozenset({"ik", "joint_limits", "kinematics", "model_file", "posed_model", "retime"})

    consumes = frozenset({"gripper_actions", "objects"})  # what rwsdk.canonical_actions must make for it (rwsdk.actions)

    def __init__(self, spec: ArmSpec):
        bad = sorted(set(spec.retarget) - set(_IK_FIELDS))
        if bad:
            raise ValidationError(f"{spec.spec_path}: [retarget]", f"keys among {', '.join(_IK_FIELDS)}", repr(bad))
        self.spec = spec
        self.name = spec.id

    @classmethod
    def from_directory(cls, directory: str | Path) -> ArmEmbodiment:
        """Build from a robot directory (``spec.toml`` + ``README.md`` + ``LICENSE``)."""
        return cls(load_spec(Path(directory), "arm"))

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

    def pan_plane(self, model: RobotModel | None = None) -> PanPlane | None:
        """The pan-plane geometry of ``model`` (default :attr:`model`) when the spec's ``[kinematics].orientation``
        is ``"pan_plane"``, else None.

        Raises:
            ValidationError: the model's chain is not a pan + 3 flex + roll chain.
        """
        if self.spec.orientation != "pan_plane":
            return None
        where = f"{self.spec.spec_path}: [kinematics].orientation"
        return pan_plane_geometry(self.model if model is None else model, self.spec.home, where)

    def tcp_targets(self, grasp: GraspAction, model: RobotModel | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(T, 4, 4) TCP targets of ``grasp`` the IK is asked for, and (T,) [rad] orientation dropped per frame.

        With ``orientation = "full"`` these are the grasp poses (angle 0 on valid frames); with ``"pan_plane"``
        their orientations are projected onto the ones ``model`` (default :attr:`model`, i.e. at the spec's
        base pose) can realise, at the approach pitch of the grasp anchor frame (:func:`project_targets`,
        anchored at :func:`choose_anchor`). NaN where the grasp frame is not valid.
        """
        valid = np.asarray(grasp.valid, bool)
        return self._asked(np.where(valid[:, None, None], grasp.ee_poses, np.nan), valid, model)

    def _asked(
        self, targets: np.ndarray, valid: np.ndarray, model: RobotModel | None
    ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """:meth:`tcp_targets` of raw TCP targets (T, 4, 4) (NaN where not ``valid``)."""
        plane = self.pan_plane(model)
        if plane is None or not valid.any():
            return targets, np.where(valid, 0.0, np.nan)
        return project_targets(targets, valid, plane, choose_anchor(targets, valid))

    def placed_model(
        self, grasp: GraspAction, ik_backend: str = "builtin", options: IKOptions | None = None
    ) -> tuple[RobotModel, float]:
        """The model placed for ``grasp`` and the base yaw [rad] about the canonical z axis.

        ``[base].placement = "fixed"``: :attr:`model` and 0. ``"around_object"``: the yaw reaching the most
        key frames (:func:`rwsdk.embodiments.arm.placement.choose_yaw`).
        """
        valid = np.asarray(grasp.valid, bool)
        if self.spec.base.placement == "fixed" or not valid.any():
            return self.model, 0.0
        options = options or self.ik_options()
        closure = np.asarray(grasp.closure, float)
        keys = key_frames(valid, closure)
        raw = np.where(valid[:, None, None], grasp.ee_poses, np.nan)
        yaw, _ = choose_yaw(
            self.model, lambda y: self._asked(yaw_pose(-y) @ raw, valid, self.model)[0], keys, self.spec.home, ik_backend,
            options, self.spec.base.keep_out, closure[keys] >= HOLDING,
        )  # fmt: skip
        if yaw == 0.0:
            return self.model, 0.0
        return self.model.with_base(yaw_pose(yaw) @ self.spec.base.pose), yaw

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
        """Plain metadata (no model loading): id, kind, maker, dof, licence, tags, model source, gripper, base, sim
        and grasp settings."""
        s = self.spec
        version = installed_version(s.model)  # None when not installed: listed all the same
        return {
            "id": s.id,
            "name": s.name,
            "kind": s.kind,
            "maker": s.maker,
            "dof": s.dof,
            "licence": s.licence,
            "tags": list(s.tags),
            "capabilities": sorted(self.capabilities),
            "model": {**dataclasses.asdict(s.model), "wheel_version": version},
            "ee_frame": s.ee_frame,
            "joints": list(s.joints),
            "home": s.home.tolist(),
            "orientation": s.orientation,
            "tcp_offset": s.tcp.tolist(),
            "gripper": s.gripper.to_dict(),
            "base": {
                "pose": s.base.pose.tolist(),
                "table_z": s.base.table_z,
                "reach_box": s.base.reach_box,
                "placement": s.base.placement,
                "keep_out": s.base.keep_out,
            },
            "retarget": dict(s.retarget),
            "sim": s.sim.to_dict(),
            "grasp": s.grasp.to_dict(),
            "spec": str(s.spec_path),
        }

    # --- retargeting ----------------------------------------------------------------------------

    def retarget_actions(
        self, grasp: GraspAction, *, ik_backend: str = "builtin", options: IKOptions | None = None, anchor: int | None = None,
        retime: bool | RetimeOptions = False, smoothing: bool | PoseFilter = False,
    ) -> RobotTrajectory:  # fmt: skip
        """Joint trajectory (arm + gripper columns) following ``grasp`` (canonical frame).

        Args:
            grasp: gripper poses (T, 4, 4) and closure (T,) in the canonical frame.
            ik_backend: ``"builtin"``, ``"pink"``, ``"mink"`` or ``"placo"``.
            options: IK options; default :meth:`ik_options` with dt = the median frame period.
            anchor: frame solved first from the home posture (see :mod:`rwsdk.embodiments.arm.anchored`); default the
                valid frame nearest the canonical origin (the object at the first grasp).
            retime: slow the demo down where the joint velocity limits make the arm lag behind reachable targets
                (:mod:`rwsdk.embodiments.arm.retime`; True = default :class:`RetimeOptions`). The trajectory then
                has more frames than ``grasp``, at the same period; ``metadata["source_time"]`` (M,) [s] maps each
                back to the grasp's clock. ``metadata["retime"]`` says whether and why (not) it was retimed.
            smoothing: the SE(3) filter of the gripper poses before IK (:mod:`rwsdk.core.smoothing`; True =
                :data:`DEFAULT_FILTER`). Off here: a given grasp action is followed as given; :meth:`retarget` (hand-
                derived actions, what :func:`rwsdk.retarget` runs) turns it on. The filtered poses are the targets
                (``targets``, residuals); ``metadata["filter"]`` records the filter (``{"name": "none"}`` when off) and
                how far it moved them (``max_shift_m``, ``max_turn_rad``).

        Raises:
            FrameMismatchError: ``grasp`` is not in the canonical frame.
        """
        if not isinstance(grasp, GraspAction):
            raise ValidationError(f"{self.name}.retarget_actions(grasp)", "an rwsdk.GraspAction", type(grasp).__name__)
        if grasp.frame != "canonical":
            raise FrameMismatchError("canonical", grasp.frame, f"{self.name}.retarget_actions")
        if not isinstance(retime, (bool, RetimeOptions)):
            raise ValidationError(f"{self.name}.retarget_actions.retime", "a bool or a RetimeOptions", type(retime).__name__)
        if not isinstance(smoothing, (bool, PoseFilter)):
            raise ValidationError(f"{self.name}.retarget_actions.smoothing", "a bool or a PoseFilter", type(smoothing).__name__)
        pose_filter = DEFAULT_FILTER if smoothing is True else smoothing or None
        record: dict[str, Any] = {"name": "none"}
        if pose_filter is not None:
            grasp, record = smooth_grasp(grasp, pose_filter)
        traj = self._retarget_filtered(grasp, ik_backend, options, anchor, retime)
        return dataclasses.replace(traj, metadata={**traj.metadata, "filter": record})

    def _retarget_filtered(
        self, grasp: GraspAction, ik_backend: str, options: IKOptions | None, anchor: int | None, retime: bool | RetimeOptions
    ) -> RobotTrajectory:  # fmt: skip
        """:meth:`retarget_actions` of the (already filtered) ``grasp``."""
        t, n = grasp.timestamps, grasp.num_frames
        if options is None:
            options = self.ik_options(float(np.median(np.diff(t))) if n > 1 else None)
        if anchor is not None and not (0 <= anchor < n and np.asarray(grasp.valid, bool)[anchor]):
            raise ValidationError(f"{self.name}.retarget_actions.anchor", f"a valid frame index in [0, {n})", repr(anchor))
        placement = self.placed_model(grasp, ik_backend, options)
        search: dict[str, Any] = {}  # the branch search of the first solve, reused by the retimed re-solves
        first = self._solve(grasp, ik_backend, options, anchor, placement, search)
        if retime is False:
            return first
        ropts = RetimeOptions() if retime is True else retime
        vlim = np.asarray(placement[0].velocity_limit, float)

        def solve(g: GraspAction, o: IKOptions, source_t: np.ndarray | None) -> RobotTrajectory:
            a = anchor
            if anchor is not None and source_t is not None:  # the valid retimed frame nearest the anchor's source time
                a = int(np.argmin(np.where(np.asarray(g.valid, bool), np.abs(source_t - t[anchor]), np.inf)))
            return self._solve(g, ik_backend, o, a, placement, search)

        return retime_solve(solve, grasp, first, options, vlim, ropts)

    def _solve(
        self, grasp: GraspAction, ik_backend: str, options: IKOptions, anchor: int | None,
        placement: tuple[RobotModel, float], search: dict[str, Any] | None = None,
    ) -> RobotTrajectory:  # fmt: skip
        """:meth:`retarget_actions` of ``grasp`` on the placed model ``placement`` = (model, base yaw [rad]), no retiming.

        A gripper declared ``[gripper].symmetric`` (full orientation task) whose solve leaves valid frames unreached
        or in self-collision is solved again with every target turned by pi about its approach axis (the same grasp
        for it); the solve with more reached, collision-free frames is kept (``metadata["half_turn"]``). Where the
        kept solve still has valid frames in self-collision, the sequence is solved again from the other
        collision-free IK branches at the anchor frame (:func:`rwsdk.embodiments.arm.anchored.anchor_alternatives`,
        at most :data:`BRANCHES`, nearest home first), keeping the one with more reached, collision-free frames
        (``metadata["anchor_branch"]``: None from home, else the index of the branch).

        ``search``, shared by the solves of one retarget call (the retimer's re-solves of the same demo, anchored at
        the same source time): a search records its winner there; a later solve tries that branch first and searches
        again only if collisions remain, at most :data:`SEARCHES` searches per call (on the real TACO take with the
        mesh grasp site, panda searched 16 branches in each of 8 retime rounds and none cleared the collisions:
        71 s; ur5e's first retimed round needs a second search, which clears them).
        """
        valid = np.asarray(grasp.valid, bool)

        def key(traj: RobotTrajectory) -> tuple[int, int]:  # (reached and collision-free, -colliding) valid frames
            hit = np.asarray(traj.self_collision, bool)[valid]
            return int((np.asarray(traj.converged, bool)[valid] & ~hit).sum()), -int(hit.sum())

        best = self._solve_once(grasp, ik_backend, options, anchor, placement, False)
        if not valid.any() or key(best)[0] == int(valid.sum()):
            return best
        if self.spec.gripper.symmetric and self.spec.orientation == "full":
            turned = self._solve_once(grasp, ik_backend, options, anchor, placement, True)
            best = turned if key(turned)[0] > key(best)[0] else best
        if key(best)[1] == 0:
            return best
        a = int(best.metadata["anchor_frame"])
        done = (int(valid.sum()), 0)
        earlier = None if search is None else search.get("winner", False)
        if earlier is not False and earlier is not None:  # the earlier winner first
            traj = self._solve_once(grasp, ik_backend, options, a, placement, earlier[1], (earlier[2], earlier[3]))
            best = traj if key(traj) > key(best) else best
        if earlier is not False and (key(best)[1] == 0 or search["searches"] >= SEARCHES):
            return best  # solved by the earlier winner, or the searches of this call are spent
        turns = (False, True) if self.spec.gripper.symmetric and self.spec.orientation == "full" else (False,)
        asked = self.tcp_targets(grasp, placement[0])[0][a]
        branches = [
            (float(np.linalg.norm(q0 - self.spec.home)), half, k, q0)
            for half in turns
            for k, q0 in enumerate(anchor_alternatives(
                placement[0], asked @ HALF_TURN_Z if half else asked, self.spec.home, ik_backend, options
            ))
        ]  # fmt: skip
        winner = None
        for pick in sorted(branches, key=lambda b: b[0])[:BRANCHES]:
            traj = self._solve_once(grasp, ik_backend, options, a, placement, pick[1], (pick[2], pick[3]))
            if key(traj) > key(best):
                best, winner = traj, pick
            if key(best) == done:
                break
        if search is not None:
            search["winner"] = winner if winner is not None else (earlier or None)
            search["searches"] = search.get("searches", 0) + 1
        return best

    def _solve_once(
        self, grasp: GraspAction, ik_backend: str, options: IKOptions, anchor: int | None,
        placement: tuple[RobotModel, float], half_turn: bool, branch: tuple[int, np.ndarray] | None = None,
    ) -> RobotTrajectory:  # fmt: skip
        """One solve of :meth:`_solve`; ``half_turn``: the targets turned by pi about their z (approach) axis;
        ``branch``: (index, (n,) configuration) the anchor frame starts from instead of the home posture."""
        from rwsdk.conventions import pose_errors

        t, n = grasp.timestamps, grasp.num_frames
        valid = np.asarray(grasp.valid, bool)
        q_arm = np.tile(self.spec.home, (n, 1))
        pos = np.full(n, np.nan)
        rot = np.full(n, np.nan)
        converged = np.zeros(n, bool)
        collision = np.zeros(n, bool)
        ms, iters = 0.0, 0
        src = hold_indices(valid)
        closure_all = np.asarray(grasp.closure, float)
        model, yaw = placement
        asked, dropped = self.tcp_targets(grasp, model)
        if half_turn:
            asked = asked @ HALF_TURN_Z
        if valid.any():
            if anchor is None:
                anchor = choose_anchor(grasp.ee_poses, valid)
            start = self.spec.home if branch is None else branch[1]
            sol = solve_anchored(model, asked[src], anchor, start, ik_backend, options)
            q_arm = sol.q.copy()
            q_arm[~valid] = q_arm[src[~valid]]  # invalid frames hold the solution of the frame they copy
            p, r = pose_errors(model.fk_batch(q_arm[valid]), asked[valid])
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
            targets=asked,
            metadata={
                "backend": ik_backend,
                "solver_ms_per_frame": ms,
                "iterations": iters,
                "valid_frames": int(valid.sum()),
                "anchor_frame": anchor,
                "hand": grasp.side,
                "model_source": self.spec.model.label,
                "model_format": self.spec.model.format,
                "gripper_in_model": self.spec.gripper.in_model,
                "pos_tol_m": options.pos_tol,
                "rot_tol_rad": options.rot_tol,
                "orientation_task": self.spec.orientation,
                "base_placement": self.spec.base.placement,
                "base_yaw_rad": yaw,
                "half_turn": half_turn,
                "anchor_branch": None if branch is None else branch[0],
                "base_pose": model.base_pose.tolist(),
                "orientation_dropped_max_rad": float(np.nanmax(dropped)) if np.isfinite(dropped).any() else None,
                "orientation_dropped_mean_rad": float(np.nanmean(dropped)) if np.isfinite(dropped).any() else None,
                "grasp": dict(grasp.metadata),  # what the grasp estimator did (e.g. closing_alignment)
            },
        )

    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) of the arm columns (the first ``dof`` columns of a trajectory); the gripper
        columns come from the stroke mapping and lie in their open..closed range by construction."""
        return self.model.lower.copy(), self.model.upper.copy()

    def grasp_options(self, estimator: str, given: dict[str, Any] | None = None) -> dict[str, Any]:
        """Options for the grasp ``estimator`` that makes this arm's gripper actions: the spec's ``[grasp]`` defaults
        for that estimator (:class:`rwsdk.embodiments.arm.settings.GraspDefaults`) under the ``given`` ones (a given
        option wins). Read by :func:`rwsdk.retarget` before the canonical-actions stage."""
        return self.spec.grasp.for_estimator(estimator, dict(given or {}))

    def retarget(
        self,
        actions: CanonicalActions,
        *,
        hand: str = "right",
        ik_backend: str = "builtin",
        options: IKOptions | None = None,
        retime: bool | RetimeOptions = False,
        smoothing: bool | PoseFilter = True,
    ) -> RobotTrajectory:
        """Retarget the gripper actions of ``hand`` (:class:`rwsdk.actions.CanonicalActions`, canonical frame).

        The actions come from :func:`rwsdk.canonical_actions` (the grasp estimator runs there, with
        :meth:`grasp_options`); :func:`rwsdk.retarget` does both steps from a demo. ``options`` are the IK options;
        ``retime`` and ``smoothing`` as in :meth:`retarget_actions`, but ``smoothing`` is on by default: these
        gripper poses come from a tracked hand and carry its jitter (docs/embodiments/arms.md, "Real captures").

        Raises:
            ValidationError: ``actions`` is not a CanonicalActions (a demo: make its actions first) or has no gripper
                actions for ``hand``.
            FrameMismatchError: the actions are not in the canonical frame.
        """
        if not isinstance(actions, CanonicalActions):
            raise ValidationError(
                f"{self.name}.retarget(actions)",
                "rwsdk.CanonicalActions (from rwsdk.canonical_actions(demo); or call rwsdk.retarget(demo, embodiment))",
                type(actions).__name__,
            )
        if actions.frame != "canonical":
            raise FrameMismatchError("canonical", actions.frame, f"{self.name}.retarget (call rwsdk.canonicalize(demo) first)")
        grasp = actions.grasp(hand, f"{self.name}.retarget")
        return self.retarget_actions(grasp, ik_backend=ik_backend, options=options, retime=retime, smoothing=smoothing)

    def posed_model(self, trajectory: RobotTrajectory) -> Any:
        """The model file posed by ``trajectory`` (arm columns first, then gripper columns), the base where the
        trajectory put it (``metadata["base_pose"]``, else the spec's): :func:`rwsdk.embodiments.arm.posed.posed_arm`."""
        from rwsdk.embodiments.arm.posed import posed_arm

        base = trajectory.metadata.get("base_pose")
        return posed_arm(self, trajectory.q, tuple(trajectory.joint_names), None if base is None else np.asarray(base, float))

    def __repr__(self) -> str:
        return f"ArmEmbodiment({self.name!r}, {self.spec.model.label})"
