"""A MuJoCo scene for one replay: robot + position servos, table, demo objects, cameras, weld constraints.

World frame = the canonical frame A of the demo (z up). The robot is placed at its model's base pose;
every robot joint gets a position servo (the trajectory's joints follow the trajectory, the others hold
the value the embodiment locks them at). A site ``tcp`` sits at the embodiment's TCP. Each object is a
free body (or, for an object that does not rest on the table, a body fixed where it is); the *target*
object (the one the replay judges) has a weld equality ``grasp_<name>`` (ee body -> object, inactive at
start) for the explicit ``weld`` grasp mode.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rwsdk.conventions import matrix_to_quat_wxyz
from rwsdk.errors import ValidationError
from rwsdk_mujoco.objects import ObjectGeometry, add_object
from rwsdk_mujoco.robot_mjcf import load_robot_spec

TIMESTEP = 0.002  # [s]
ARM_KP, ARM_KV, ARM_FORCE = 20000.0, 400.0, 1000.0  # [N m/rad], [N m s/rad], [N m]
FINGER_KP, FINGER_KV, FINGER_FORCE = 6000.0, 20.0, 40.0  # same units per metre for prismatic fingers: the force
# limit binds once a finger stops 6.7 mm short of its closed target, so a slide-finger gripper grips with its rated
# force whatever the object's width, as a force-controlled gripper does (Franka Hand: 70 N continuous); with 600 N/m
# the grip was 600 N/m x the travel left, 3-4 N a finger on the TACO roller's 2.5 cm rim (panda and sawyer dropped
# it in the carry; 6000: both lift it); generated box demos seeds 0-9: panda 10/10, sawyer 9/10 with either
KNUCKLE_KP, KNUCKLE_KV, KNUCKLE_FORCE = 40.0, 1.0, 4.0  # hinge finger joints (linkage drivers, the SO-100 jaw)
FINGER_DAMPING_RATIO = 3.0  # hinge finger servos: at least this damping ratio for the armature they drive (overdamped:
# with 1.0 the xArm fingers, 0.1 kg m^2 per linkage joint, hit the box at 4 rad/s in the speed-2 demos and bounced off)


@dataclass
class Scene:
    """A compiled scene and the indices a replay needs.

    Attributes:
        model, data: ``mujoco.MjModel`` / ``mujoco.MjData``.
        columns: trajectory column index -> actuator id (columns with no joint in the scene are absent).
        qpos_of_column: trajectory column index -> qpos address.
        tcp_site: id of the ``tcp`` site.
        ee_body: id of the body carrying the TCP.
        objects: object name -> (body id, qpos address of its free joint (-1: fixed), weld equality id (-1: none)).
        target: name of the object the replay judges (the first of ``objects``), None without objects.
        robot_bodies: ids of the robot's bodies.
        table_z: [m] height of the table top.
        finger_dofs: dof addresses of the trajectory's gripper columns (columns that are not arm joints).
        cameras: the cameras a render shows, in panel order.
        posed: set for a posed scene (:mod:`rwsdk_mujoco.posed`).
    """

    model: Any
    data: Any
    columns: dict[int, int]
    qpos_of_column: dict[int, int]
    tcp_site: int
    ee_body: int
    objects: dict[str, tuple[int, int, int]] = field(default_factory=dict)
    robot_bodies: frozenset[int] = frozenset()
    table_z: float = 0.0
    servo_tau: np.ndarray = field(default_factory=lambda: np.zeros(0))
    mimic: tuple[tuple[int, int, float, float], ...] = ()
    composed_gripper: str | None = None
    finger_dofs: tuple[int, ...] = ()
    target: str | None = None
    cameras: tuple[str, ...] = ("third_person", "wrist")
    posed: Any = None  # posed (floating-base) scenes: (free joint qpos address, joint -> qpos address, link -> body id)
    shown: dict[str, int] = field(default_factory=dict)  # object name -> mocap id of a shown (visual-only) object


def _look_at(eye: np.ndarray, target: np.ndarray) -> list[float]:
    """MuJoCo camera ``xyaxes`` (6,) looking from ``eye`` to ``target`` with world z up."""
    fwd = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(fwd, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    return [*x, *np.cross(x, fwd)]


def _servo(
    spec: Any, joint: Any, prismatic: bool, lo: float, hi: float, finger: bool = False, inertia: float = 0.0,
    gripper: Any = None,
) -> Any:  # fmt: skip
    """Position servo on ``joint``. A driven finger joint takes ``gripper.servo_kp`` / ``servo_force`` when the
    spec gives them; a hinge finger servo gets a damping ratio of at least ``FINGER_DAMPING_RATIO`` for
    ``inertia`` [kg m^2] (the armature it drives, linkage followers included)."""
    import mujoco

    kp, kv, f = (FINGER_KP, FINGER_KV, FINGER_FORCE) if prismatic else (ARM_KP, ARM_KV, ARM_FORCE)
    if finger and not prismatic:
        kp, kv, f = KNUCKLE_KP, KNUCKLE_KV, KNUCKLE_FORCE
    if gripper is not None and joint.name in gripper.joints:
        kp = getattr(gripper, "servo_kp", None) or kp
        f = getattr(gripper, "servo_force", None) or f
    if finger and not prismatic:
        kv = max(kv, 2.0 * FINGER_DAMPING_RATIO * np.sqrt(kp * inertia))
    act = spec.add_actuator(name=f"servo_{joint.name}", target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.gaintype, act.biastype = mujoco.mjtGain.mjGAIN_FIXED, mujoco.mjtBias.mjBIAS_AFFINE
    act.gainprm[0] = kp
    act.biasprm[:3] = [0.0, -kp, -kv]
    act.forcelimited, act.forcerange = True, [-f, f]
    act.ctrlrange = [lo, hi] if hi > lo else [-2 * np.pi, 2 * np.pi]
    act.ctrllimited = True
    return act


def _apply_sim_settings(spec: Any, model: Any, sim: Any) -> None:
    """The arm spec's ``[sim]`` settings on the MjSpec: arm joint armature floor, friction cone, impratio."""
    import mujoco

    if sim is None:
        return
    if sim.armature is not None:
        arm = set(model.joint_names)
        for joint in spec.joints:
            if joint.name in arm:
                joint.armature = max(float(joint.armature), float(sim.armature))
    if sim.cone is not None:
        spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC if sim.cone == "elliptic" else mujoco.mjtCone.mjCONE_PYRAMIDAL
    if sim.impratio is not None:
        spec.option.impratio = float(sim.impratio)


def build_scene(
    model: Any, joint_names: tuple[str, ...], objects: list[tuple[ObjectGeometry, np.ndarray]], table_z: float,
    gripper: Any = None, finger_collision: bool = True, sim: Any = None, spec: Any = None,
    shown: tuple[ObjectGeometry, ...] = (),
) -> Scene:  # fmt: skip
    """Compile a scene for ``model`` (RobotModel) with trajectory columns ``joint_names`` and ``objects``.

    Args:
        model: the embodiment's :class:`rwsdk.kinematics.RobotModel` (model file, base pose, TCP).
        joint_names: the trajectory's q columns; the arm joints (``model.joint_names``) must all be in the file.
        objects: (geometry, initial pose (4, 4) in A, free) per object, the target first; ``free`` False fixes
            the object in the world (a 2-tuple is free).
        table_z: [m] table top height in A.
        gripper: the arm's GripperSpec; when its fingers are not in the model file and its ``source`` names an
            installed gripper MJCF, that gripper is attached (:mod:`rwsdk_mujoco.gripper_mjcf`).
        finger_collision: give the links of ``gripper.collision_from_visual`` collision geometry from their
            visual meshes (:mod:`rwsdk_mujoco.visual_collision`).
        sim: the arm's :class:`rwsdk.embodiments.arm.settings.SimSettings` (``[sim]``): an armature floor for the
            arm joints, the friction cone and ``impratio``; None or unset fields keep the shared defaults.
        spec: the robot's ``mujoco.MjSpec`` when it is not ``model``'s file alone (a floating hand, an arm carrying a
            hand: :mod:`rwsdk_mujoco.hand_scene`); None loads ``model``'s file (:func:`load_robot_spec`).
        shown: objects only shown (a kinematic replay of a trajectory's own objects): mocap bodies ``obj_<name>``,
            visual only, massless, posed by the replay (:attr:`Scene.shown`).

    Raises:
        ValidationError: an arm joint or the ee frame is not in the MuJoCo model.
    """
    import mujoco

    spec = load_robot_spec(model) if spec is None else spec
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.noslip_iterations = 0
    # one constraint solve over the whole scene instead of one per constraint island (MuJoCo's default): the scene is
    # one robot and one object, so the islands are at most two and finding them each step costs more than it saves
    # (3-5 % of a step; the replay reports are unchanged, see docs/simulation.md "Speed")
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_ISLAND
    _apply_sim_settings(spec, model, sim)
    composed, tied = None, set()
    if gripper is not None and finger_collision and getattr(gripper, "collision_from_visual", ()):
        from rwsdk_mujoco.visual_collision import add_visual_collision

        add_visual_collision(spec, tuple(gripper.collision_from_visual))
    if gripper is not None and not gripper.in_model:
        from rwsdk_mujoco.gripper_mjcf import attach_gripper, gripper_file, linkage_mimics

        if gripper_file(gripper) is not None:
            composed = str(attach_gripper(spec, model.ee_frame, gripper))
            tied = {m.joint for m in linkage_mimics(spec, gripper)}
    for geom in spec.geoms:  # composed gripper geoms too: robot geoms collide with the scene only
        if geom.contype or geom.conaffinity:
            geom.contype, geom.conaffinity = 1, 0
    finger_joints = set() if gripper is None else {*gripper.joints, *(m.joint for m in gripper.mimic)}
    robot_body_names = {b.name for b in spec.bodies if b.name != "world"}
    joints = {j.name: j for j in spec.joints}
    missing = [n for n in model.joint_names if n not in joints]
    if missing:
        raise ValidationError(f"mujoco scene({model.name}).joints", f"arm joints present in {model.source_path}", repr(missing))
    ee = spec.body(model.ee_frame)
    if ee is None:
        raise ValidationError(f"mujoco scene({model.name}).ee_frame", "a body of the MuJoCo model", repr(model.ee_frame))
    tcp = np.asarray(model.tcp_offset, float)
    ee.add_site(name="tcp", pos=tcp[:3, 3], quat=matrix_to_quat_wxyz(tcp[:3, :3]), size=[0.005, 0.005, 0.005], rgba=[0, 1, 0, 1])
    # wrist camera: 10 cm behind the TCP and 7 cm off to the palm side, looking at a point 3 cm beyond the TCP
    eye_l = np.array([0.07, 0.0, -0.10])
    fwd = np.array([0.0, 0.0, 0.03]) - eye_l
    fwd /= np.linalg.norm(fwd)
    cam_x = np.array([0.0, -1.0, 0.0])  # image right = -y of the TCP (the closing axis lies across the image)
    cam_R_l = np.column_stack([cam_x, np.cross(-fwd, cam_x), -fwd])  # MuJoCo cameras look along their -z
    ee.add_camera(name="wrist", pos=tcp[:3, :3] @ eye_l + tcp[:3, 3], quat=matrix_to_quat_wxyz(tcp[:3, :3] @ cam_R_l), fovy=70.0)
    inertia = {n: float(j.armature) for n, j in joints.items()}
    for m in () if gripper is None else gripper.mimic:  # a linkage driver moves its followers' armature too
        if m.joint in tied and m.driver in inertia:
            inertia[m.driver] += m.multiplier**2 * float(joints[m.joint].armature)
    for name, j in joints.items():
        if j.type not in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE) or name in tied:
            continue  # linkage followers are moved by their joint equality, not a servo
        prismatic = j.type == mujoco.mjtJoint.mjJNT_SLIDE
        _servo(spec, j, prismatic, float(j.range[0]), float(j.range[1]), name in finger_joints, inertia[name], gripper)
    table = spec.worldbody.add_body(name="table", pos=[0.0, -0.2, table_z - 0.02])
    table.add_geom(name="table_top", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.7, 0.7, 0.02], rgba=[0.6, 0.5, 0.4, 1],
                   friction=[1.0, 0.005, 0.0001], contype=1, conaffinity=1)  # fmt: skip
    spec.worldbody.add_light(name="sun", pos=[0.0, 0.0, 2.0], dir=[0.0, 0.0, -1.0], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    eye = np.array([0.75, 0.45, table_z + 0.55])
    target = np.array([0.0, -0.2, table_z + 0.12])
    spec.worldbody.add_camera(name="third_person", pos=eye, xyaxes=_look_at(eye, target), fovy=50.0)
    objects = [(o[0], o[1], o[2] if len(o) > 2 else True) for o in objects]
    for i, (geom, pose, free) in enumerate(objects):
        add_object(spec, geom, pose, free=free)
        if i == 0:
            eq = spec.add_equality(name=f"grasp_{geom.name}", type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY)
            eq.name1, eq.name2, eq.active = model.ee_frame, f"obj_{geom.name}", False
    for geom in shown:
        add_shown_object(spec, geom)
    try:
        m = spec.compile()
    except ValueError as exc:  # MuJoCo's compiler rejects the geometry it was given
        why = str(exc).replace("\n", " ")
        raise ValidationError(f"mujoco scene({model.name})", "a scene MuJoCo can compile", why) from None
    d = mujoco.MjData(m)
    columns, qadr = {}, {}
    for c, name in enumerate(joint_names):
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        if jid >= 0:
            columns[c] = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"servo_{name}")
            qadr[c] = int(m.jnt_qposadr[jid])
    for name, value in getattr(model, "locked_values", {}).items():
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"servo_{name}")
        if jid >= 0 and aid >= 0 and name not in joint_names:
            d.qpos[m.jnt_qposadr[jid]], d.ctrl[aid] = value, value
    objs = {}
    for geom, _, free in objects:
        bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"obj_{geom.name}")
        jid = int(m.body_jntadr[bid])
        eq_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, f"grasp_{geom.name}")
        objs[geom.name] = (bid, int(m.jnt_qposadr[jid]) if free else -1, eq_id)
    robot = frozenset(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in robot_body_names)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tcp")
    tau = -m.actuator_biasprm[:, 2] / m.actuator_gainprm[:, 0]
    mimic = []
    for mm in () if gripper is None else gripper.mimic:
        aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"servo_{mm.joint}")
        if aid >= 0 and mm.driver in joint_names and joint_names.index(mm.driver) in columns:
            mimic.append((aid, columns[joint_names.index(mm.driver)], mm.multiplier, mm.offset))
    fingers = tuple(
        int(m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, joint_names[c])])
        for c in columns
        if joint_names[c] not in model.joint_names
    )
    target = objects[0][0].name if objects else None
    sc = Scene(
        m, d, columns, qadr, site, int(m.site_bodyid[site]), objs, robot, table_z, tau, tuple(mimic), composed, fingers, target
    )
    sc.shown = {g.name: int(m.body_mocapid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"obj_{g.name}")]) for g in shown}
    return sc


def add_shown_object(spec: Any, geom: ObjectGeometry) -> Any:
    """``geom`` as a mocap body ``obj_<name>`` of ``spec``: visual only (no contact), massless; returns the body."""
    import mujoco

    body = spec.worldbody.add_body(name=f"obj_{geom.name}", mocap=True)
    for i, verts in enumerate(geom.pieces):
        spec.add_mesh(name=f"obj_{geom.name}_piece{i}", uservert=verts.ravel().tolist())
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"obj_{geom.name}_piece{i}", rgba=[0.85, 0.35, 0.2, 1.0],
            contype=0, conaffinity=0, mass=0.0,
        )  # fmt: skip
    return body
