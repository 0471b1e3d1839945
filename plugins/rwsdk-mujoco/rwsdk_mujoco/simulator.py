"""MujocoSimulator: the ``mujoco`` simulator plugin (entry point group ``rwsdk.simulators``)."""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

import numpy as np

from rwsdk.conventions import rotation_angle
from rwsdk.errors import FrameMismatchError, ValidationError
from rwsdk.plugins import has_capability
from rwsdk_mujoco.clock import source_frames
from rwsdk_mujoco.episode import Tolerances, Trace, bystanders, run_kinematic, run_physics, tcp_pose
from rwsdk_mujoco.report import MODES, ReplayReport
from rwsdk_mujoco.trajectory_objects import posing_shown, shown_objects


def _hold_mask(demo: Any, obj: str, gripper: np.ndarray, source: np.ndarray) -> tuple[np.ndarray, bool]:
    """(T,) bool trajectory frames in the demo's ``hold`` segments of ``obj``, and True; without hold segments in
    the demo, the frames where the gripper command is >= 0.5, and False (the demo does not say it holds ``obj``:
    a closure that establishes no grasp on it is then not a failure).

    ``source`` (T,) int: the demo frame each trajectory frame plays (:func:`source_frames`).
    """
    segs = [s for s in getattr(demo, "segments", ()) if s.label == "hold" and s.object in (None, obj)]
    if not segs:
        return np.asarray(gripper, float) >= 0.5, False
    mask = np.zeros(demo.num_frames, bool)
    for s in segs:
        mask[s.start : min(s.end, demo.num_frames)] = True
    return mask[source], True


def _geometry_key(geometry: Any) -> str:
    """Content digest of an object's collision geometry (name and convex pieces): the scene cache's key, so a
    different mesh never reuses a compiled scene (an ``id()`` can be reused once its object is freed)."""
    import hashlib

    h = hashlib.sha1(geometry.name.encode())
    for piece in geometry.pieces:
        h.update(np.ascontiguousarray(piece, dtype=np.float64).tobytes())
    return h.hexdigest()


REST_TOL = 0.01  # [m] an object whose lowest point is within this of the table top rests on it (free body)


def target_object(demo: Any, name: str | None = None) -> Any:
    """The demo object a replay judges: ``name`` if given; else the object of the demo's first ``hold`` segment
    that names one; else, of the objects with a mesh, the one whose tracked position moves the most (the
    manipulated one; the first on ties). None for a demo without objects.

    Raises:
        ValidationError: ``name`` is not an object of the demo, or no object has a mesh.
    """
    objects = list(getattr(demo, "objects", ()) or ())
    if not objects:
        return None
    names = [o.name for o in objects]
    if name is not None:
        if name not in names:
            raise ValidationError("MujocoSimulator.replay(object)", f"one of the demo's objects {names}", repr(name))
        return objects[names.index(name)]
    for seg in getattr(demo, "segments", ()):
        if seg.label == "hold" and seg.object in names:
            return objects[names.index(seg.object)]
    meshed = [o for o in objects if o.mesh is not None and np.asarray(o.valid, bool).any()]
    if not meshed:
        raise ValidationError("MujocoSimulator.replay(demo).objects", "an object with a mesh to simulate", f"none of {names}")

    def travel(o: Any) -> float:
        p = o.poses[np.asarray(o.valid, bool), :3, 3]
        return float(np.linalg.norm(p - p[0], axis=1).max())

    return max(meshed, key=travel)


def scene_objects(demo: Any, target: str | None = None) -> tuple[list[tuple[Any, np.ndarray, bool]], float | None]:
    """The demo's objects of a physics scene, (geometry, pose (4, 4), free) each, the target first, and the table
    height [m] (None without a demo or objects).

    The target (:func:`target_object`; ``target`` names it) sets the table height (it rests on the table at its first
    valid frame); every other object with a mesh and a valid pose is a free body when it rests on the table too
    (lowest point within :data:`REST_TOL`), else fixed where it first is; objects without a mesh or a valid pose are
    left out.
    """
    from rwsdk_mujoco.objects import object_geometry, rest_height

    tgt = None if demo is None else target_object(demo, target)
    if tgt is None:
        return [], None
    pose = tgt.poses[int(np.flatnonzero(tgt.valid)[0])]
    geoms = [(object_geometry(tgt), pose, True)]
    table_z = rest_height(geoms[0][0], pose)  # the target rests on the table at its first valid frame
    for o in demo.objects:
        if o is tgt or o.mesh is None or not np.asarray(o.valid, bool).any():
            continue
        g, p = object_geometry(o), o.poses[int(np.flatnonzero(o.valid)[0])]
        geoms.append((g, p, abs(rest_height(g, p) - table_z) <= REST_TOL))
    return geoms, table_z


def _declared_weld(embodiment: Any) -> bool:
    """Whether the embodiment's spec declares ``[gripper].sim_grasp = "weld"``."""
    gripper = getattr(getattr(embodiment, "spec", None), "gripper", None)
    return getattr(gripper, "sim_grasp", "physics") == "weld"


def placed_model(embodiment: Any, trajectory: Any, cache: dict[Any, Any] | None = None) -> Any:
    """The embodiment's RobotModel at the base pose the trajectory was retargeted for.

    An arm with ``[base].placement = "around_object"`` records its per-demo base pose in
    ``trajectory.metadata["base_pose"]`` (4 x 4); without it the model's own base pose is used. ``cache``
    keeps re-placed models (re-placing reloads the model file) by model and pose.

    Raises:
        ValidationError: ``base_pose`` is not a (4, 4) finite pose.
    """
    model = embodiment.model
    base = (getattr(trajectory, "metadata", None) or {}).get("base_pose")
    if base is None:
        return model
    try:
        base = np.asarray(base, float)
    except (TypeError, ValueError):  # base_pose = "x": not numbers at all
        raise ValidationError("trajectory.metadata['base_pose']", "a finite (4, 4) pose", repr(base)[:80]) from None
    if base.shape != (4, 4) or not np.isfinite(base).all():
        raise ValidationError("trajectory.metadata['base_pose']", "a finite (4, 4) pose", repr(np.shape(base)))
    if np.allclose(base, model.base_pose, atol=1e-12):
        return model
    key = (id(model), base.tobytes())
    if cache is None:
        return model.with_base(base)
    if key not in cache:
        cache[key] = model.with_base(base)
    return cache[key]


class MujocoSimulator:
    """Replays a :class:`rwsdk.RobotTrajectory` in MuJoCo and reports a :class:`ReplayReport`.

    ``replay(embodiment, trajectory, demo=None, mode="auto", **tolerances)``: with a demo holding one
    object, ``mode="auto"`` is ``"physics"`` when every gripper joint of the trajectory is a joint of the
    scene (fingers really close on the object) and ``"weld"`` otherwise or when the arm's spec declares
    ``[gripper].sim_grasp = "weld"``; without objects it is ``"kinematic"``. The mode used is in every report.
    Dexterous hands and arm + hand composites replay kinematically with ``"auto"`` / ``"kinematic"`` and physically
    with ``mode="physics"`` (or ``"weld"``): :mod:`rwsdk_mujoco.hand_physics`.
    """

    name = "mujoco"
    capabilities: ClassVar[frozenset[str]] = frozenset({"fk", "render", "state"})  # rwsdk.plugins.protocols.Simulator

    def __init__(self) -> None:
        self._models: dict[tuple[Any, ...], Any] = {}
        self._placed: dict[Any, Any] = {}
        self._scene: Any = None

    # --- scenes ------------------------------------------------------------------------------------

    def scene(
        self, embodiment: Any, joint_names: tuple[str, ...], demo: Any = None, compose_gripper: bool = False,
        model: Any = None, finger_collision: bool = True, target: str | None = None, shown: tuple[Any, ...] = (),
    ) -> Any:  # fmt: skip
        """A fresh :class:`rwsdk_mujoco.scene.Scene` (compiled models are cached, MjData is new).

        Objects: the target (:func:`target_object`; ``target`` names it) sets the table height (it rests on the
        table at its first valid frame); every other object with a mesh and a valid pose is a free body when it
        rests on the table too (lowest point within :data:`REST_TOL`), else fixed where it first is (on a shelf,
        in the other hand); objects without a mesh or a valid pose are left out (not in ``Scene.objects``).

        ``model``: the embodiment's RobotModel placed where the trajectory says (default ``embodiment.model``).
        ``finger_collision``: give visual-only finger links collision geometry (``[gripper].collision_from_visual``);
        off in ``weld`` mode, where the weld is the grasp and the fingers are not simulated against the object.
        ``shown``: ObjectTracks only shown, as visual mocap bodies (a kinematic replay of a trajectory's own objects).
        """
        import mujoco

        from rwsdk_mujoco.objects import object_geometry
        from rwsdk_mujoco.scene import build_scene

        if model is None:
            if not has_capability(embodiment, "model_file"):
                raise ValidationError(
                    f"MujocoSimulator: embodiment {getattr(embodiment, 'name', embodiment)!r}",
                    "an embodiment declaring 'model_file' (one RobotModel from a model file, e.g. an arm) or 'posed_model'",
                    type(embodiment).__name__,
                )
            model = embodiment.model
        geoms, table_z = scene_objects(demo, target)
        if table_z is None:
            spec = getattr(embodiment, "spec", None)
            table_z = float(spec.base.table_z) if spec is not None else float(model.base_pose[2, 3])
        spec = getattr(embodiment, "spec", None)
        gripper = getattr(spec, "gripper", None) if compose_gripper else None
        visual = tuple(object_geometry(o) for o in shown)
        key = (embodiment.name, joint_names, gripper is not None, tuple((_geometry_key(g), p.tobytes(), f) for g, p, f in geoms),
               round(table_z, 6), np.asarray(model.base_pose).tobytes(), finger_collision,
               tuple(_geometry_key(g) for g in visual))  # fmt: skip
        if key not in self._models:
            sim = getattr(spec, "sim", None)  # the arm's [sim] settings (armature floor, friction cone)
            self._models[key] = build_scene(model, joint_names, geoms, table_z, gripper, finger_collision, sim, shown=visual)
        sc = self._models[key]
        sc.data = mujoco.MjData(sc.model)
        for name, value in getattr(model, "locked_values", {}).items():
            jid = mujoco.mj_name2id(sc.model, mujoco.mjtObj.mjOBJ_JOINT, name)
            aid = mujoco.mj_name2id(sc.model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"servo_{name}")
            if jid >= 0 and aid >= 0 and name not in joint_names:
                sc.data.qpos[sc.model.jnt_qposadr[jid]], sc.data.ctrl[aid] = value, value
        self._scene = sc
        return sc

    # --- the protocol --------------------------------------------------------------------------------

    def replay(
        self, embodiment: Any, trajectory: Any, demo: Any = None, mode: str = "auto", on_frame: Any = None,
        compose_gripper: bool = True, object: str | None = None, **tolerances: float,
    ) -> ReplayReport:  # fmt: skip
        """Replay ``trajectory`` (canonical frame) with ``embodiment`` and ``demo``'s objects.

        The report judges one object, the target (:func:`target_object`: ``object`` names it, else the demo's
        hold segments or the object that moves most); the others are in the scene and their displacement is
        reported (``other_objects``). When the demo has no ``hold`` segment for the target, the frames where
        the gripper command is >= 0.5 count as holding only once a grasp is established on it; a replay that
        never holds the target succeeds when it ends where the demo's does (the robot did not knock it away).

        ``on_frame(k)``, if given, runs after each trajectory frame k (the scene is :attr:`last_scene`).
        ``compose_gripper``: attach the spec's gripper MJCF where the model file has no fingers (see
        :mod:`rwsdk_mujoco.gripper_mjcf`); False keeps the bare flange (then ``auto`` means ``weld``).

        Raises:
            ValidationError: unknown mode or tolerance, physics mode without fingers, mismatched lengths.
            FrameMismatchError: the demo is not canonical.
        """
        if mode not in ("auto", *MODES):
            raise ValidationError("MujocoSimulator.replay.mode", f"one of auto, {', '.join(MODES)}", repr(mode))
        known = {f.name for f in dataclasses.fields(Tolerances)}
        if set(tolerances) - known:
            raise ValidationError(
                "MujocoSimulator.replay options", f"tolerances among {sorted(known)}", repr(sorted(set(tolerances) - known))
            )
        tol = Tolerances(**tolerances)
        if demo is not None and demo.frame != "canonical":
            raise FrameMismatchError("canonical", demo.frame, "MujocoSimulator.replay (call rwsdk.canonicalize(demo) first)")
        if not has_capability(embodiment, "model_file"):
            from rwsdk_mujoco.hand_physics import is_composite, is_hand, replay_hand

            if mode in ("physics", "weld") and (is_hand(embodiment) or is_composite(embodiment)):
                return replay_hand(self, embodiment, trajectory, demo, mode, on_frame, object, tol)
            if has_capability(embodiment, "posed_model"):
                return self._replay_posed(embodiment, trajectory, demo, mode, on_frame)
            self.scene(embodiment, ())  # raises the typed error
        names = tuple(trajectory.joint_names)
        model = placed_model(embodiment, trajectory, self._placed)
        arm = tuple(model.joint_names)
        if names[: len(arm)] != arm:
            raise ValidationError(
                f"MujocoSimulator.replay(trajectory of {trajectory.embodiment!r})",
                f"{embodiment.name} joints {list(arm)} first",
                repr(list(names)),
            )
        q, t = np.asarray(trajectory.q, float), np.asarray(trajectory.timestamps, float)
        has_obj = demo is not None and len(demo.objects) > 0
        auto = mode == "auto"
        if auto:
            mode = "physics" if has_obj else "kinematic"
            if has_obj and _declared_weld(embodiment):
                mode = "weld"  # the spec says its fingers were measured not to hold the object (report.mode says so)
        if mode != "kinematic" and not has_obj:
            raise ValidationError(
                "MujocoSimulator.replay(demo)", f"a canonical demo with an object for mode {mode!r}", repr(demo)
            )
        physical = mode != "kinematic"
        shown: tuple[Any, ...] = ()
        if not physical:  # a kinematic replay shows the trajectory's own objects, posed per frame
            holder, _, source = shown_objects(trajectory, demo)
            shown = tuple(holder.objects) if source == "trajectory" else ()
        sc = self.scene(
            embodiment, names, demo if physical else None, compose_gripper and physical, model, mode != "weld", object, shown
        )
        missing = [n for n in names if n not in model.joint_names and names.index(n) not in sc.columns]
        if mode == "physics" and missing:
            if not auto:
                raise ValidationError(
                    "MujocoSimulator.replay(mode='physics')", "gripper joints in the model file", f"missing {missing}"
                )
            mode = "weld"  # explicit in the report: the model file has no fingers to close
        ref = model.fk_batch(q[:, : model.nq])
        if mode == "kinematic":
            tr = run_kinematic(sc, q, posing_shown(sc, shown, on_frame))
        else:
            obj = demo.object(sc.target)
            played = source_frames(trajectory, demo)  # retimed trajectories: more frames than the demo
            g = np.zeros(len(t)) if trajectory.gripper is None else np.asarray(trajectory.gripper, float)
            from rwsdk_mujoco.objects import object_geometry

            half = object_geometry(obj).half_extent
            hold, demo_holds = _hold_mask(demo, obj.name, g, played)
            tr = run_physics(sc, q, t, hold, g, mode == "weld", tol, half, on_frame)
        ee = np.linalg.norm(tr.tcp[:, :3, 3] - ref[:, :3, 3], axis=1)
        held = mode != "kinematic" and demo_holds and bool(hold.any())
        follow = None
        if mode != "kinematic":
            from rwsdk_mujoco.follow import follow_checks

            follow = follow_checks(tr.obj, obj.poses, played, hold, tol.pos_tol, tol.hold_rot_tol, tol.lift_ratio)
        target = None if mode == "kinematic" else obj
        ik_none = not np.asarray(trajectory.converged, bool).any()  # the replay plays an arm that reached no target
        rep = self._report(
            embodiment.name, mode, tr, ee, target, held, tol, len(t), float(t[-1] - t[0]), follow=follow, ik_none=ik_none
        )
        if mode != "kinematic":
            others, omitted = bystanders(sc, tr, demo)
            rep = dataclasses.replace(
                rep, object=sc.target, other_objects=others, omitted_objects=omitted, setdown=tuple(tr.setdown)
            )
        fingers = [n for n in names if n not in model.joint_names]
        source = sc.composed_gripper or (
            "model file" if fingers and all(names.index(n) in sc.columns for n in fingers) else "none"
        )
        return dataclasses.replace(rep, gripper_model=source)

    def _replay_posed(self, embodiment: Any, trajectory: Any, demo: Any, mode: str, on_frame: Any) -> ReplayReport:
        """Kinematic replay of an embodiment that poses its own model file (a humanoid, a hand). The objects shown
        (mocap bodies from their meshes) are the trajectory's own, posed per trajectory frame, when it carries any
        (``RobotTrajectory.objects``: the box moves with the robot's hands); else ``demo``'s, where it recorded them
        (:func:`rwsdk_mujoco.trajectory_objects.shown_objects`)."""
        import mujoco

        from rwsdk_mujoco.objects import object_geometry
        from rwsdk_mujoco.posed import build_posed_scene, run_posed

        if mode not in ("auto", "kinematic"):
            raise ValidationError(
                f"MujocoSimulator.replay({embodiment.name}, mode={mode!r})",
                "mode 'kinematic' (or 'auto'): this embodiment is replayed kinematically",
                f"{mode!r}",
            )
        pm = embodiment.posed_model(trajectory)
        holder, played, _ = shown_objects(trajectory, demo)
        shown = [] if holder is None else [o for o in holder.objects if o.mesh is not None and np.asarray(o.valid, bool).any()]
        objs = tuple((o.name, _geometry_key(object_geometry(o))) for o in shown)  # a scene per model and object set
        key = ("posed", embodiment.name, str(pm.source_path), objs)
        if key not in self._models:
            self._models[key] = build_posed_scene(pm, holder if shown else None)
        sc = self._models[key]
        sc.data = mujoco.MjData(sc.model)
        self._scene = sc
        err = run_posed(sc, pm, on_frame, holder, played if shown else None)
        t = np.asarray(trajectory.timestamps, float)
        tr = Trace(np.empty((0, 4, 4)), None, 0.0, 0, 0, None, [])  # nothing collides in a posed scene
        rep = self._report(
            embodiment.name, "kinematic", tr, err, None, False, Tolerances(), len(t), float(t[-1] - t[0]), tracked="links"
        )
        return dataclasses.replace(rep, gripper_model="none")

    def _report(
        self, emb: str, mode: str, tr: Any, ee: np.ndarray, target: Any, held: bool, tol: Tolerances, n: int, sim_s: float,
        tracked: str = "TCP", follow: list[Any] | None = None, ik_none: bool = False,
    ) -> ReplayReport:  # fmt: skip
        pos_err = rot_err = tilt = None
        failed_hold = next((f for f in follow or () if f.reason), None)
        fail, reason = None, ""
        if mode == "kinematic":
            if ee.max() > 1e-3:
                fail, reason = int(np.argmax(ee > 1e-3)), f"simulated {tracked} off the trajectory's FK by {ee.max():.3g} m"
        else:
            goal = target.poses[int(np.flatnonzero(target.valid)[-1])]
            final = tr.obj[-1]
            pos_err = float(np.linalg.norm(final[:3, 3] - goal[:3, 3]))
            rot_err = float(rotation_angle(goal[:3, :3].T @ final[:3, :3]))
            tilt = float(np.arccos(np.clip(goal[:3, 2] @ final[:3, 2], -1.0, 1.0)))
            if held and not tr.grasp_frames:
                fail, reason = n - 1, "no grasp established in a hold segment (object not within reach of the closed gripper)"
            elif tr.dropped_at is not None:
                fail, reason = tr.dropped_at, f"object dropped during a hold segment (moved > {tol.drop_tol} m from the TCP)"
            elif failed_hold is not None:
                fail, reason = failed_hold.end, failed_hold.reason
            elif pos_err > tol.pos_tol or tilt > tol.tilt_tol or (tol.rot_tol is not None and rot_err > tol.rot_tol):
                fail, reason = (
                    n - 1,
                    f"final object pose off the demo's by {pos_err:.3f} m / tilt {tilt:.3f} rad / rotation {rot_err:.3f} rad",
                )
        if ik_none:  # whatever the object did (left where it lay, the follow checks pass), the arm followed no target
            fail, reason = 0, "IK converged on none of the trajectory's frames (0 %): the arm reached no gripper target"
        return ReplayReport(
            embodiment=emb, mode=mode, success=fail is None, failure_frame=fail, reason=reason,
            ee_error_max=float(ee.max()), ee_error_mean=float(ee.mean()), max_penetration=float(tr.penetration),
            contact_events=tr.contact_events, slip_events=tr.slip_events, object_pos_error=pos_err, object_rot_error=rot_err,
            dropped=tr.dropped_at is not None, grasp_frames=tuple(tr.grasp_frames), frames=n, sim_seconds=sim_s,
            tolerances=dict(vars(tol)), object_tilt_error=tilt, holds=tuple(f.as_dict() for f in follow or ()),
        )  # fmt: skip

    def render(self, embodiment: Any, trajectory: Any, demo: Any, out: Any, **options: Any) -> tuple[Any, ReplayReport]:
        """Replay and write an MP4 (see :func:`rwsdk_mujoco.render.render_replay`); returns (path, report)."""
        from rwsdk_mujoco.render import render_replay

        return render_replay(self, embodiment, trajectory, demo, out, **options)

    @property
    def last_scene(self) -> Any:
        """The :class:`rwsdk_mujoco.scene.Scene` of the last replay (None before one)."""
        return self._scene

    # --- conformance hooks ----------------------------------------------------------------------------

    def get_state(self) -> np.ndarray:
        """Full integration state of the last replay's MjData (``mj_getState``, mjSTATE_INTEGRATION)."""
        import mujoco

        if self._scene is None:
            raise ValidationError("MujocoSimulator.get_state", "a replay first", "no replay yet")
        m, d = self._scene.model, self._scene.data
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        state = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, state, spec)
        return state

    def set_state(self, state: np.ndarray) -> None:
        """Restore a state from :meth:`get_state` into the current scene."""
        import mujoco

        if self._scene is None:
            raise ValidationError("MujocoSimulator.set_state", "a replay first", "no replay yet")
        m, d = self._scene.model, self._scene.data
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        if np.shape(state) != (mujoco.mj_stateSize(m, spec),):
            raise ValidationError(
                "MujocoSimulator.set_state.state", f"({mujoco.mj_stateSize(m, spec)},) array", str(np.shape(state))
            )
        mujoco.mj_setState(m, d, np.asarray(state, float), spec)
        mujoco.mj_forward(m, d)

    def tcp_pose(self, embodiment: Any, q: Any) -> np.ndarray:
        """(4, 4) TCP pose in A of arm joints ``q`` (n,) from MuJoCo's kinematics."""
        import mujoco

        from rwsdk_mujoco.episode import set_joint_positions

        sc = self.scene(embodiment, tuple(embodiment.model.joint_names))
        set_joint_positions(sc, np.asarray(q, float))
        mujoco.mj_kinematics(sc.model, sc.data)
        return tcp_pose(sc)
