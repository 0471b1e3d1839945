"""Physical replay of dexterous hands and the arm + hand composite (issue 18 item 1) on the bundled real TACO grasp.

The scene pieces are checked against MuJoCo and Pinocchio directly (the floating wrist reaches the planned palm; the
composite holds both model files with the palm on the flange); the helpers against hand-made inputs; and the replay
on the real take (reflected: its 'right' MANO hand is a left hand's mirror image) for two hands and the composite.
The full table is benchmarks/replay_hands_real.py (docs/embodiments/hands.md).
"""

from __future__ import annotations

import functools
import warnings
from importlib.resources import files

import mujoco
import numpy as np
import pytest
from mujoco_testlib import simulator
from rwsdk_mujoco import hand_physics as hp
from rwsdk_mujoco.episode import set_joint_positions, tcp_pose
from rwsdk_mujoco.hand_scene import build_floating_hand, grasp_centre
from rwsdk_mujoco.simulator import scene_objects

import rwsdk
from rwsdk.errors import FileFormatError, ValidationError

TAKE = files("rwsdk") / "samples" / "taco_20231104_010" / "taco_20231104_010.npz"


@functools.cache
def taco() -> rwsdk.HOIDemo:
    pytest.importorskip("rwsdk_readers")
    from rwsdk.embodiments.hand.reflect import reflected

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the reader's mirrored-hand note
        return rwsdk.canonicalize(reflected(rwsdk.load_demo(str(TAKE))))[0]


@functools.cache
def trajectory(name: str) -> rwsdk.RobotTrajectory:
    return rwsdk.retarget(taco(), rwsdk.get_embodiment(name), contact=True)


def test_the_floating_wrist_puts_the_palm_where_the_trajectory_asks() -> None:
    """MuJoCo's kinematics of the 6-DoF wrist columns + finger columns = the planned palm poses (Pinocchio's)."""
    emb, traj = rwsdk.get_embodiment("inspire-right"), trajectory("inspire-right")
    palm = np.asarray(traj.ee_poses)
    ref, wrist = hp.wrist_columns(palm)
    geoms, table_z = scene_objects(taco())
    sc = build_floating_hand(emb, ref, geoms, table_z)
    centre = grasp_centre(emb)
    for k in range(0, traj.num_frames, 9):
        set_joint_positions(sc, np.r_[wrist[k], traj.q[k]])
        mujoco.mj_kinematics(sc.model, sc.data)
        np.testing.assert_allclose(tcp_pose(sc), palm[k] @ centre, atol=1e-9)
    limits = sc.model.actuator_forcerange[[sc.columns[c] for c in range(6)]]
    np.testing.assert_allclose(limits[:, 1], [100.0] * 3 + [10.0] * 3)  # the spec's [sim] defaults
    finger = sc.columns[6]
    assert sc.model.actuator_forcerange[finger, 1] == emb.spec.sim.finger_force
    assert sc.model.actuator_gainprm[finger, 0] == emb.spec.sim.finger_kp


def test_wrist_columns_refuse_a_palm_that_turns_into_the_gimbal_lock() -> None:
    turn = np.tile(np.eye(4), (3, 1, 1))
    c, s = np.cos(1.6), np.sin(1.6)
    turn[2, :3, :3] = [[c, 0, s], [0, 1, 0], [-s, 0, c]]  # 92 deg about y from the first two frames
    turn[1, :3, :3] = [[c, 0, -s], [0, 1, 0], [s, 0, c]]
    with pytest.raises(ValidationError, match="84 deg"):
        hp.wrist_columns(turn)


def test_hold_from_contact_fills_short_gaps_and_needs_the_thumb() -> None:
    contact = np.zeros((12, 3), bool)
    contact[2:10, 0] = True  # thumb
    contact[2:5, 1] = contact[7:10, 1] = True  # index, with a 2-frame gap
    np.testing.assert_array_equal(np.flatnonzero(hp.contact_hold(contact, ("thumb", "index", "middle"))), np.arange(2, 10))
    contact[:, 0] = False
    assert not hp.contact_hold(contact, ("thumb", "index", "middle")).any()


def test_the_closure_step_is_bounded_by_its_amount_and_the_joint_limits() -> None:
    emb = rwsdk.get_embodiment("inspire-right")
    finger, sign = hp.closure_directions(emb)
    lo, hi = emb.joint_limits()
    names = emb.kinematics.names
    for name in ("joint_r_index_proximal", "joint_r_middle_distal", "joint_r_pinky_proximal"):
        assert sign[names.index(name)] == 1  # the Inspire's fingers flex towards their upper limits
    T = 20
    q = np.tile(0.5 * (lo + hi), (T, 1))
    q[:, names.index("joint_r_index_proximal")] = hi[names.index("joint_r_index_proximal")] - 0.1
    contact, hold = np.ones((T, 5), bool), np.r_[np.zeros(5), np.ones(10), np.zeros(5)].astype(bool)
    out, extra = hp.squeezed(q, contact, hold, finger, sign, 0.3, lo, hi)
    assert np.abs(extra).max() == pytest.approx(0.3) and (out >= lo - 1e-12).all() and (out <= hi + 1e-12).all()
    assert extra[:, names.index("joint_r_index_proximal")].max() == pytest.approx(0.1)  # clipped at the limit
    assert not extra[:3].any()  # nothing before the hold (the ramp starts at its edge)


def test_a_hand_spec_sim_table_is_validated(tmp_path) -> None:
    from rwsdk.embodiments.hand.sim import parse_hand_sim
    from rwsdk.embodiments.toml_table import Table

    path = tmp_path / "spec.toml"
    assert parse_hand_sim(Table({}, path, "")).finger_force == 2.0
    ok = parse_hand_sim(Table({"sim": {"finger_force": 1.5, "squeeze": 0, "reason": "measured"}}, path, ""))
    assert ok.finger_force == 1.5 and ok.squeeze == 0.0
    for bad in ({"finger_kp": -1, "reason": "x"}, {"finger_kp": 1}, {"grip": 1, "reason": "x"}):
        with pytest.raises(FileFormatError, match=r"\[sim\]"):
            parse_hand_sim(Table({"sim": bad}, path, ""))


@pytest.mark.parametrize("name", ["allegro-right", "ability-right", "inspire-right"])
def test_a_hand_carries_the_real_roller_with_its_fingers(name: str) -> None:
    """The roller is a free body from its mesh, never welded: the fingers close on it (the closure step), it rises with
    the hand by at least half the human's 0.185 m and ends the hold within 3 cm / 0.3 rad of the human's roller
    (the report's success). Measured 2026-12-24 (benchmarks/replay_hands_real.py, object following with its
    correction pass): allegro-right 0.2 cm / 0.02 rad (its spec's [sim] finger_force 5 N m; 17 cm off at 2 N m),
    ability-right 0.4 cm / 0.08 rad, inspire-right 1.1 cm / 0.05 rad (1.2 cm / 0.37 and 1.6 cm / 0.17 rad with the
    reading at the grasp alone)."""
    emb = rwsdk.get_embodiment(name)
    rep = simulator().replay(emb, trajectory(name), taco(), mode="physics", hold_rot_tol=0.3)
    assert rep.mode == "physics" and rep.object == "roller" and rep.gripper_model == "model file"
    assert rep.hand["hold_source"] == "human fingertip contact" and rep.hand["squeeze_max_rad"] > 0
    assert rep.hand["palm_clearance_max_m"] > 0.005  # the retargeted palm sat in the roller
    assert rep.hand["finger_force"] == emb.spec.sim.finger_force
    assert len(rep.holds) == 1 and rep.grasp_frames and not rep.dropped
    hold = rep.holds[0]
    assert hold["human_lift"] > 0.15 and hold["sim_lift"] >= 0.5 * hold["human_lift"]
    assert hold["pos_error"] <= 0.03 and hold["rot_error"] <= 0.3
    assert rep.success, rep.reason


def test_refollow_puts_an_object_that_sat_offset_in_the_grasp_where_the_human_had_it() -> None:
    """If the object sat at a fixed offset ``off`` in the commanded grasp centre (not the offset the first reading
    assumed), the corrected targets carry it, so held, onto the human's poses; frames after the hold move as its last."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(3)
    T = 30
    hold = np.r_[np.zeros(5), np.ones(20), np.zeros(5)].astype(bool)
    weight = np.r_[np.zeros(5), np.ones(25)]
    goal = np.tile(np.eye(4), (T, 1, 1))
    goal[:, :3, 3] = np.cumsum(rng.normal(0, 0.005, (T, 3)), axis=0)
    goal[:, :3, :3] = Rotation.from_rotvec(np.outer(np.linspace(0, 0.5, T), [0, 0, 1])).as_matrix()
    lift = np.eye(4)
    lift[:3, :3], lift[:3, 3] = Rotation.from_rotvec([0.0, 0.3, 0.0]).as_matrix(), [0.0, 0.0, 0.05]
    human = goal @ lift  # the human's object a fixed way in the commanded grasp centre (the smoothing keeps it)
    off = np.eye(4)
    off[:3, :3], off[:3, 3] = Rotation.from_rotvec([0.2, 0.0, 0.1]).as_matrix(), [0.01, -0.02, 0.03]
    out = hp.refollow(goal, goal @ off, human, hold, weight)
    np.testing.assert_allclose((out @ off)[hold], human[hold], atol=1e-9)
    np.testing.assert_allclose(out[:5], goal[:5])  # nothing before the follow weight rises
    np.testing.assert_allclose(out[25:], (out[24] @ np.linalg.inv(goal[24]))[None] @ goal[25:], atol=1e-12)


def test_the_composite_replays_arm_and_hand_in_one_physics_scene() -> None:
    emb = rwsdk.get_embodiment("ur5e-inspire-right")
    sim = simulator()
    rep = sim.replay(emb, trajectory("ur5e-inspire-right"), taco(), mode="physics", hold_rot_tol=0.3)
    assert rep.mode == "physics" and rep.object == "roller" and rep.hand["wrist"] == "arm"
    m, d = sim.last_scene.model, sim.last_scene.data
    for joint in emb.joint_names:  # both model files' joints, servoed, in one scene
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"servo_{joint}") >= 0
    palm = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"hand_{emb.hand.side_spec.palm_frame}")
    flange = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, emb.arm.spec.ee_frame)
    T = lambda b: np.vstack([np.c_[d.xmat[b].reshape(3, 3), d.xpos[b]], [0, 0, 0, 1]])  # noqa: E731
    np.testing.assert_allclose(np.linalg.solve(T(flange), T(palm)), emb.mount, atol=1e-6)  # the palm on the flange
    for joint, limit in (("shoulder_lift_joint", 150.0), ("wrist_1_joint", 28.0)):  # the file's own motors (UR rated)
        a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"servo_{joint}")
        np.testing.assert_allclose(m.actuator_forcerange[a], [-limit, limit])
    # the human reaches from the robot's side: the base stands farther back than the UR5e spec's 0.45 m
    assert trajectory("ur5e-inspire-right").metadata["arm"]["base_shift_m"] > 0.1
    # holds the real roller as the floating hands do: grasped, carried up with the human's, no drop
    assert rep.success, rep.reason
    hold = rep.holds[0]
    assert hold["pos_error"] < 0.03 and hold["rot_error"] < 0.3 and not rep.dropped
    assert hold["sim_lift"] > 0.8 * hold["human_lift"]


def test_the_composite_re_solve_stays_on_the_arm_s_ik_branch() -> None:
    """_arm_resolve (the palm clearance's re-solve) of the TACO plan with the palms moved 2 cm up on two runs of
    frames: warm-started from the frame before each run, the joints step at most 0.2 rad per frame (a re-anchored
    solve jumped 6.4 rad between frames 15 / 16 and at 120) and the arm's palm lands on the moved poses."""
    emb = rwsdk.get_embodiment("ur5e-inspire-right")
    traj = trajectory("ur5e-inspire-right")
    palm = hp.palm_poses(emb, traj)
    moved = np.zeros(len(palm), bool)
    moved[10:60] = moved[110:140] = True
    target = palm.copy()
    target[moved, 2, 3] += 0.02
    q = hp._arm_resolve(emb, traj, target, moved)
    np.testing.assert_array_equal(q[~moved], np.asarray(traj.q)[~moved, :6])
    assert np.abs(np.diff(q, axis=0)).max() < 0.2
    reached = hp._arm_palms(emb, traj, q)
    err = np.linalg.norm(reached[moved, :3, 3] - target[moved, :3, 3], axis=1)
    assert np.median(err) < 0.01
