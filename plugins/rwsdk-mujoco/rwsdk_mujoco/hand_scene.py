"""MuJoCo scenes of dexterous hands: a floating hand that follows the retargeted palm, and an arm carrying a hand.

*Floating hand*: the hand model's palm body and everything below it (a model file's forearm and wrist joints, or
the humanoid a Dex3 hand ships in, are left out) on a 6-DoF actuated wrist: three slide joints along the axes of
a reference palm pose (the mean palm rotation of the trajectory, placed at its first palm position), then three
hinges, the intrinsic x-y-z Euler angles of the palm rotation relative to that reference (the reference keeps the
angles away from the gimbal lock at +-90 deg for any trajectory turning less than 90 deg from its mean). Each wrist
joint has a position servo whose force / torque is limited by the hand spec's ``[sim]`` (``base_force``,
``base_torque``: :mod:`rwsdk.embodiments.hand.sim`), as an arm carrying the hand would be.

*Arm + hand* (a composite with ``mount = "model-root"``): the arm's model file placed where the trajectory's TCP
poses put it, the hand model's top body on the arm's ``ee_frame`` body, the hand file's world frame at the spec's
``mount_offset`` in the flange frame (so the palm sits at the composite's ``mount``), arm joints servoed as an arm's
(:mod:`rwsdk_mujoco.scene`) but with the torque limits of the arm model file's own actuators where it has them
(:func:`file_torque_limits`: a force-limited arm yields where the hand meets the object, as the floating wrist does).

In both, every finger joint gets a position servo with the spec's ``finger_kp`` / ``finger_force``; mimic joints
follow their driver's target; a ``tcp`` site sits at the hand's grasp centre (:func:`grasp_centre`). The rest of
the scene (table, the demo's objects as free bodies from their meshes, cameras) is :func:`rwsdk_mujoco.scene.build_scene`.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from rwsdk.conventions import make_pose
from rwsdk.errors import ValidationError
from rwsdk_mujoco.robot_mjcf import load_robot_spec
from rwsdk_mujoco.scene import Scene, build_scene

PREFIX = "hand_"  # names of the attached hand's elements (joints get their own names back)
WRIST_JOINTS = ("wrist_x", "wrist_y", "wrist_z", "wrist_rx", "wrist_ry", "wrist_rz")
WRIST_LINK_MASS = 0.05  # [kg] each of the six wrist links (massless bodies cannot move in MuJoCo)
WRIST_ARMATURE = (1.0, 0.01)  # [kg] slides, [kg m^2] hinges: the reflected inertia of an arm's drives
WRIST_KP = (5000.0, 300.0)  # [N/m], [N m/rad]: 8 Hz and 12 Hz on a ~2 kg hand + armature
WRIST_DAMPING_RATIO = 1.0
CONTACT = {"cone": "elliptic", "impratio": 10.0, "noslip_iterations": 0}  # friction of hand scenes (module docstring)
FINGER_ARMATURE = 0.005  # [kg m^2] every hand joint (load_robot_spec's 0.05 floor made the fingers lag the plan by 0.3 s)


def hand_model_spec(hand: Any) -> Any:
    """The ``mujoco.MjSpec`` of ``hand``'s model file (a :class:`rwsdk.embodiments.hand.HandEmbodiment`), assembled
    when the spec says so, at the identity, gravity-compensated (:func:`rwsdk_mujoco.robot_mjcf.load_robot_spec`)."""
    from rwsdk.embodiments.model_source import resolve

    sd = hand.side_spec
    path, package_dirs = resolve(sd.model)
    if sd.assemble is not None:
        from rwsdk.embodiments.hand.mjcf_assemble import assemble

        path = assemble(path, sd.assemble)
    source = SimpleNamespace(
        name=hand.name, source_path=path, source_format=sd.model.format, package_dirs=tuple(package_dirs),
        base_pose=np.eye(4),
    )  # fmt: skip
    return load_robot_spec(source)


def grasp_centre(hand: Any) -> np.ndarray:
    """(4, 4) the hand's grasp centre in its palm frame: halfway from the palm origin to the centroid of the
    fingertip points of the open hand (the rest pose), the palm's axes. The replay measures a grasp (object within
    reach) and a drop (object moving away) from it, as it does from an arm's TCP."""
    tips = hand.points(hand.rest_pose()[None])[0, hand.tip_indices]
    return make_pose(np.eye(3), 0.5 * tips.mean(axis=0))


def _fingers(hand: Any) -> SimpleNamespace:
    """The hand as the ``gripper`` of :func:`build_scene`: finger joints (columns and mimic joints) with the spec's
    servo gains, mimic rules on the servo targets, no composed gripper file, no visual collision."""
    sd, sim = hand.side_spec, hand.spec.sim
    joints = (*hand.kinematics.names, *(m.joint for m in sd.mimic))
    return SimpleNamespace(
        joints=joints, mimic=tuple(sd.mimic), in_model=True, collision_from_visual=(), servo_kp=sim.finger_kp,
        servo_force=sim.finger_force,
    )  # fmt: skip


def _attach(spec: Any, parent: Any, child: Any, body: str, hand: Any, at: np.ndarray | None = None) -> str:
    """Attach ``child``'s body ``body`` (with its subtree) to body ``parent`` of ``spec`` on a frame at ``at`` (4, 4)
    in ``parent`` ([m]; the identity when None); the hand's joints keep their names (its other elements get
    :data:`PREFIX`). Returns the attached body's name.

    Raises:
        ValidationError: the body or a finger joint is not in the hand's model file.
    """
    src = child.body(body)
    if src is None:
        raise ValidationError(f"mujoco hand scene({hand.name}).palm_frame", "a body of the hand's model file", repr(body))
    for j in child.joints:  # a finger's reflected drive inertia, not load_robot_spec's floor for arm joints
        j.armature = FINGER_ARMATURE
    for key in ("njmax", "nconmax", "nuser_jnt", "nuser_site", "nuser_tendon", "nuser_actuator", "nuser_sensor"):
        setattr(child, key, getattr(spec, key))  # the scene's sizes win (MuJoCo warns of each conflict otherwise)
    frame = parent.add_frame() if at is None else parent.add_frame(pos=at[:3, 3], quat=_quat(at))
    frame.attach_body(src, PREFIX, "")
    return PREFIX + body


def _rename_joints(spec: Any, names: tuple[str, ...]) -> None:
    for j in spec.joints:
        if j.name.startswith(PREFIX) and j.name[len(PREFIX) :] in names:
            j.name = j.name[len(PREFIX) :]


def _tune_wrist(scene: Scene, force: float, torque: float) -> None:
    """Wrist servo gains: :data:`WRIST_KP`, damping ratio :data:`WRIST_DAMPING_RATIO` for the hand's mass / inertia
    plus the armature, force / torque limits from the hand spec."""
    import mujoco

    m, d = scene.model, scene.data
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    for i, name in enumerate(WRIST_JOINTS):
        a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"servo_{name}")
        j = int(m.actuator_trnid[a, 0])
        dof = int(m.jnt_dofadr[j])
        mass = float(M[dof, dof])  # joint-space inertia: the hand and the links below it plus the armature
        kp = WRIST_KP[0] if i < 3 else WRIST_KP[1]
        kv = 2.0 * WRIST_DAMPING_RATIO * np.sqrt(kp * mass)
        limit = force if i < 3 else torque
        m.actuator_gainprm[a, 0] = kp
        m.actuator_biasprm[a, :3] = [0.0, -kp, -kv]
        m.actuator_forcerange[a] = [-limit, limit]
        m.actuator_ctrlrange[a] = [-10.0, 10.0] if i < 3 else [-2 * np.pi, 2 * np.pi]
    scene.servo_tau = -m.actuator_biasprm[:, 2] / m.actuator_gainprm[:, 0]


def build_floating_hand(hand: Any, reference: np.ndarray, objects: list, table_z: float) -> Scene:
    """Scene of ``hand`` (HandEmbodiment) on the 6-DoF wrist whose zero is the palm at ``reference`` (4, 4) in A.

    Trajectory columns: :data:`WRIST_JOINTS` then the hand's. ``objects``, ``table_z``: as :func:`build_scene`.
    """
    import mujoco

    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body(name="wrist_ref", pos=reference[:3, 3], quat=_quat(reference))
    for i, name in enumerate(WRIST_JOINTS):
        body = body.add_body(name=f"{name}_link", mass=WRIST_LINK_MASS, inertia=[1e-4] * 3, gravcomp=1.0)
        axis = np.eye(3)[i % 3]
        kind = mujoco.mjtJoint.mjJNT_SLIDE if i < 3 else mujoco.mjtJoint.mjJNT_HINGE
        body.add_joint(name=name, type=kind, axis=axis, armature=WRIST_ARMATURE[i >= 3], damping=0.0)
    child = hand_model_spec(hand)
    palm = child.body(hand.side_spec.palm_frame)
    if palm is not None:
        palm.pos, palm.quat = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]  # the palm frame is the wrist's end
    ee = _attach(spec, body, child, hand.side_spec.palm_frame, hand)
    fingers = _fingers(hand)
    _rename_joints(spec, fingers.joints)
    model = SimpleNamespace(
        name=hand.name, joint_names=WRIST_JOINTS, ee_frame=ee, tcp_offset=grasp_centre(hand), source_path=hand.name,
        locked_values={}, base_pose=np.eye(4),
    )  # fmt: skip
    sc = build_scene(model, (*WRIST_JOINTS, *hand.kinematics.names), objects, table_z, fingers, spec=spec)
    _tune_wrist(sc, hand.spec.sim.base_force, hand.spec.sim.base_torque)
    _contact_model(sc)
    return sc


def _contact_model(scene: Scene) -> None:
    import mujoco

    m = scene.model
    m.opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC if CONTACT["cone"] == "elliptic" else mujoco.mjtCone.mjCONE_PYRAMIDAL
    m.opt.impratio = float(CONTACT["impratio"])
    m.opt.noslip_iterations = int(CONTACT["noslip_iterations"])


def build_arm_hand(composite: Any, arm_model: Any, objects: list, table_z: float) -> Scene:
    """Scene of an arm + hand composite: ``arm_model`` (the arm's RobotModel placed where the trajectory puts it)
    with the hand model's top body on its ``ee_frame`` body (mount ``"model-root"``, the hand file's world frame at
    the spec's ``mount_offset``: the palm at ``composite.mount``). Trajectory columns: the
    composite's (arm joints, then the hand's). The ``tcp`` site is the hand's grasp centre."""
    hand = composite.hand
    spec = load_robot_spec(arm_model)
    child = hand_model_spec(hand)
    tops = list(child.worldbody.bodies)
    if len(tops) != 1:
        raise ValidationError(f"mujoco scene({composite.name})", "a hand model with one top-level body", f"{len(tops)}")
    flange = spec.body(arm_model.ee_frame)
    if flange is None:
        raise ValidationError(f"mujoco scene({composite.name}).ee_frame", "a body of the arm model", arm_model.ee_frame)
    _attach(spec, flange, child, tops[0].name, hand, at=np.asarray(composite.spec.mount_offset, float))
    fingers = _fingers(hand)
    _rename_joints(spec, fingers.joints)
    model = SimpleNamespace(
        name=composite.name, joint_names=tuple(arm_model.joint_names), ee_frame=arm_model.ee_frame,
        tcp_offset=np.asarray(composite.mount) @ grasp_centre(hand), source_path=arm_model.source_path,
        locked_values=getattr(arm_model, "locked_values", {}), base_pose=arm_model.base_pose,
    )  # fmt: skip
    sim = getattr(composite.arm.spec, "sim", None)
    sc = build_scene(model, tuple(composite.joint_names), objects, table_z, fingers, sim=sim, spec=spec)
    _arm_torque_limits(sc, arm_model)
    _contact_model(sc)
    return sc


def file_torque_limits(arm_model: Any) -> dict[str, float]:
    """[N m] per joint: the torque limit of the arm model file's own actuator on it (an MJCF's ``ctrlrange`` of a
    ``motor``, ``forcerange`` otherwise, the joint's ``actuatorfrcrange``; robosuite's UR5e: the UR's rated 150 N m
    on the base, shoulder and elbow, 28 N m on the wrists); none for a URDF or a file without actuators."""
    import mujoco

    if getattr(arm_model, "source_format", "mjcf") == "urdf":
        return {}
    spec = mujoco.MjSpec.from_file(str(arm_model.source_path))
    out: dict[str, float] = {}
    for j in spec.joints:
        if j.actfrclimited == mujoco.mjtLimited.mjLIMITED_TRUE:
            out[j.name] = float(np.abs(j.actfrcrange).max())
    for a in spec.actuators:
        is_motor = a.gaintype == mujoco.mjtGain.mjGAIN_FIXED and a.biastype == mujoco.mjtBias.mjBIAS_NONE
        if is_motor and a.ctrllimited == mujoco.mjtLimited.mjLIMITED_TRUE:
            out[a.target] = float(np.abs(a.ctrlrange).max() * abs(a.gear[0]))
        elif a.forcelimited == mujoco.mjtLimited.mjLIMITED_TRUE:
            out[a.target] = float(np.abs(a.forcerange).max())
    return out


def _arm_torque_limits(scene: Scene, arm_model: Any) -> None:
    """The composite's arm servos limited to the model file's own torque limits (:func:`file_torque_limits`): a real
    arm carrying a hand yields where the hand meets the object (the floating hand's force-limited wrist, the same
    idea), where the arms' default servo limit (:data:`rwsdk_mujoco.scene.ARM_FORCE`) crushed the TACO roller with
    1-5 kN contact forces in the composite's closing grasp."""
    import mujoco

    m = scene.model
    for joint, limit in file_torque_limits(arm_model).items():
        a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"servo_{joint}")
        if a >= 0 and joint in arm_model.joint_names:
            m.actuator_forcerange[a] = [-limit, limit]


def _quat(T: np.ndarray) -> np.ndarray:
    from rwsdk.conventions import matrix_to_quat_wxyz

    return matrix_to_quat_wxyz(np.asarray(T, float)[:3, :3])
