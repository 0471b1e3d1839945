"""Composed linkage grippers (Robotiq 2F-85, xArm Gripper) grasp physically; weld stays an explicit mode;
the SO-100's jaws collide through their visual meshes and hold the box with its spec's [sim] settings."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from mujoco_testlib import demo, embodiment, simulator, trajectory

from rwsdk.errors import ValidationError


@pytest.mark.parametrize(
    ("arm", "seed", "file"),
    [("ur5e", 0, "robotiq_gripper_85.xml"), ("ur5e", 3, "robotiq_gripper_85.xml"), ("xarm7", 0, "xarm7_gripper.xml"),
     ("xarm7", 1, "xarm7_gripper.xml")],
    ids=["ur5e-0", "ur5e-3", "xarm7-0", "xarm7-1"],
)  # fmt: skip
def test_linkage_gripper_holds_the_box_physically(arm: str, seed: int, file: str) -> None:
    rep = simulator().replay(embodiment(arm), trajectory(arm, seed), demo(seed))
    assert rep.mode == "physics" and rep.gripper_model.endswith(file)
    assert rep.success, rep.reason
    assert rep.contact_events >= 2 and not rep.dropped
    assert rep.object_pos_error < 0.03 and rep.max_penetration < 0.01


def test_linkage_is_closed_by_joint_equalities_in_radians() -> None:
    sim = simulator()
    emb = embodiment("ur5e")
    sc = sim.scene(emb, emb.joint_names, demo(0), compose_gripper=True)
    m = sc.model
    jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "finger_joint")
    np.testing.assert_allclose(m.jnt_range[jid], [0.0, 0.8])  # the file's radians, not 0.8 degrees
    followers = [mm.joint for mm in emb.spec.gripper.mimic]
    tied = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, int(m.eq_obj1id[i])) for i in range(m.neq) if m.eq_type[i] == 2}
    assert tied == set(followers)
    assert all(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"servo_{j}") < 0 for j in followers)
    # close the driver: every follower follows its rule on the actual angle
    col = emb.joint_names.index("finger_joint")
    sc.data.ctrl[sc.columns[col]] = 0.6
    for _ in range(600):
        mujoco.mj_step(m, sc.data)
    q = {n: sc.data.qpos[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)]] for n in ["finger_joint", *followers]}
    assert q["finger_joint"] == pytest.approx(0.6, abs=0.01)
    for mm in emb.spec.gripper.mimic:
        assert q[mm.joint] == pytest.approx(mm.multiplier * q["finger_joint"] + mm.offset, abs=0.005)


def test_weld_is_an_explicit_option() -> None:
    sim = simulator()
    rep = sim.replay(embodiment("ur5e"), trajectory("ur5e"), demo(0), mode="weld")
    assert rep.mode == "weld" and rep.success, rep.reason
    bare = sim.replay(embodiment("ur5e"), trajectory("ur5e"), demo(0), compose_gripper=False)
    assert bare.mode == "weld" and bare.gripper_model == "none"
    with pytest.raises(ValidationError, match="physics"):
        sim.replay(embodiment("ur5e"), trajectory("ur5e"), demo(0), mode="physics", compose_gripper=False)


def test_so100_holds_the_box_physically_on_its_own_base_placement() -> None:
    sim = simulator()
    emb = embodiment("so100")
    for seed in (0, 1):
        traj = trajectory("so100", seed)
        rep = sim.replay(emb, traj, demo(seed))
        assert rep.mode == "physics" and rep.success, rep.reason
        assert rep.grasp_frames and not rep.dropped and rep.object_pos_error < 0.03
        sc = sim.last_scene
        base = mujoco.mj_name2id(sc.model, mujoco.mjtObj.mjOBJ_BODY, "base")
        placed = np.asarray(traj.metadata["base_pose"])
        assert np.linalg.norm(sc.model.body_pos[base] - placed[:3, 3]) < 1e-9  # the scene stands where the IK did


def test_an_arms_sim_settings_reach_its_scene_only() -> None:
    sim = simulator()
    so100, panda = embodiment("so100"), embodiment("panda")
    m = sim.scene(so100, so100.joint_names, demo(0), compose_gripper=True).model
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and m.opt.impratio == pytest.approx(10.0)
    arm = [m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in so100.model.joint_names]
    np.testing.assert_allclose(m.dof_armature[arm], 0.3)
    jaw = m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "gripper")]
    assert m.dof_armature[jaw] == pytest.approx(0.05)  # the floor is for the arm joints; the jaw keeps the shared one
    m = sim.scene(panda, panda.joint_names, demo(0), compose_gripper=True).model
    assert m.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL and m.opt.impratio == pytest.approx(1.0)
    arm = [m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in panda.model.joint_names]
    np.testing.assert_allclose(m.dof_armature[arm], 0.05)  # the shared floor (the URDF gives none)


def test_so100_jaws_collide_in_physics_mode_only() -> None:
    sim = simulator()
    emb = embodiment("so100")
    traj = trajectory("so100", 0)
    rep = sim.replay(emb, traj, demo(0), mode="physics")  # explicit: runs, the report says how it went
    assert rep.mode == "physics" and rep.contact_events >= 1
    m = sim.last_scene.model
    jaw = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "jaw")
    assert any(m.geom_bodyid[g] == jaw and m.geom_contype[g] for g in range(m.ngeom))
    sim.replay(emb, traj, demo(0), mode="weld")
    m = sim.last_scene.model
    assert not any(m.geom_bodyid[g] == jaw and m.geom_contype[g] for g in range(m.ngeom))
