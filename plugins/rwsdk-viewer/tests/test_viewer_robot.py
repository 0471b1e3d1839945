"""RobotVisual: the viewer's robot meshes sit where each embodiment's own kinematics put them (arm, hand, humanoid,
arm + hand composite), through the one ``posed_model(trajectory)`` protocol."""

from __future__ import annotations

import numpy as np
import pytest
from rwsdk_viewer.app import nearest_frames
from rwsdk_viewer.robot_visual import RobotVisual
from viewer_testlib import kind_trajectory

import rwsdk
from rwsdk.errors import ValidationError

pytest.importorskip("pinocchio")


def _links_agree(visual: RobotVisual, pm, frames) -> int:
    """Every listed link of every posed file at ``frames`` where the visual model puts it; the links checked."""
    checked = 0
    for part in pm.parts:
        for link, pos in part.links.items():
            for k in frames:
                np.testing.assert_allclose(visual.frame_pose(k, link)[:3, 3], pos[k], atol=1e-6, err_msg=f"{part.name} {link}")
            checked += 1
    return checked


@pytest.mark.parametrize("arm", ["panda", "ur5e", "so100"])  # URDF, MJCF, URDF with a mesh-only gripper
def test_arm_visual_agrees_with_embodiment_fk(arm: str) -> None:
    emb = rwsdk.get_embodiment(arm)
    traj = kind_trajectory(arm)
    visual = RobotVisual(emb.posed_model(traj))
    assert len(visual.parts) >= 5
    assert all(p.vertices.ndim == 2 and p.vertices.shape[1] == 3 and len(p.faces) > 0 for p in visual.parts)
    model = emb.model
    base = np.asarray(traj.metadata["base_pose"])
    for k in (0, traj.num_frames // 2, traj.num_frames - 1):
        tcp = visual.frame_pose(k, model.ee_frame) @ model.tcp_offset
        np.testing.assert_allclose(tcp, model.with_base(base).fk(traj.q[k, : model.nq]), atol=1e-9)
        np.testing.assert_allclose(tcp, traj.ee_poses[k], atol=1e-9)


@pytest.mark.parametrize("name", ["allegro-right", "g1", "ur5e-inspire-right"])
def test_hand_humanoid_composite_visual_agrees_with_their_fk(name: str) -> None:
    """The links each embodiment reports by its own FK (fingertips; pelvis, torso, feet; the arm's links and the
    attached hand's fingertips) are where the visual model files put them."""
    emb = rwsdk.get_embodiment(name)
    traj = kind_trajectory(name)
    pm = emb.posed_model(traj)
    visual = RobotVisual(pm)
    assert len(visual.parts) >= 5
    assert _links_agree(visual, pm, (0, traj.num_frames - 1)) >= 4
    first, last = visual.poses(0), visual.poses(traj.num_frames - 1)
    assert first.shape == (len(visual.parts), 4, 4) and np.isfinite(first).all()
    assert np.abs(first[:, :3, 3] - last[:, :3, 3]).max() > 1e-3  # the robot moves over the trajectory


def test_composite_draws_arm_and_hand_on_its_flange() -> None:
    emb = rwsdk.get_embodiment("ur5e-inspire-right")
    traj = kind_trajectory("ur5e-inspire-right")
    pm = emb.posed_model(traj)
    assert [p.source_path.name for p in pm.parts] == ["robot.xml", emb.hand.side_spec.model.path.rsplit("/", 1)[-1]]
    visual = RobotVisual(pm)
    hand_parts = [p for p in visual.parts if "/" in p.name]
    assert 0 < len(hand_parts) < len(visual.parts)  # both files are drawn
    # the palm sits on the arm's flange: the TCP pose times the inverse TCP offset times the mount
    palm = visual.frame_pose(3, emb.hand.side_spec.palm_frame)
    expected = traj.ee_poses[3] @ np.linalg.inv(emb.arm.spec.tcp) @ emb.mount
    np.testing.assert_allclose(palm[:3, 3], expected[:3, 3], atol=1e-6)


def test_a_trajectory_base_pose_moves_every_part() -> None:
    """A trajectory retargeted with a per-demo base placement (metadata["base_pose"]) is drawn at that base."""
    from rwsdk.embodiments.arm.posed import posed_arm

    emb = rwsdk.get_embodiment("so100")
    traj = kind_trajectory("so100")
    model = emb.model
    T = np.eye(4)
    T[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]  # 90 deg about z
    T[:3, 3] = [0.3, -0.2, 0.05]
    names, q = traj.joint_names, traj.q
    default = RobotVisual(posed_arm(emb, q, names)).poses(2)
    placed = RobotVisual(posed_arm(emb, q, names, T)).poses(2)
    np.testing.assert_allclose(placed, T @ np.linalg.inv(np.asarray(model.base_pose)) @ default, atol=1e-9)
    with pytest.raises(ValidationError, match="base_pose"):
        posed_arm(emb, q, names, np.eye(3))
    with pytest.raises(ValidationError, match="frame"):
        RobotVisual(posed_arm(emb, q, names)).poses(traj.num_frames)


def test_trajectory_joints_include_gripper_fingers() -> None:
    emb = rwsdk.get_embodiment("panda")
    traj = kind_trajectory("panda")
    pm = emb.posed_model(traj)
    fingers = [n for n in traj.joint_names if n not in emb.spec.joints]
    assert fingers and all(n in pm.joints for n in fingers)  # the fingers are posed (and drawn) too
    np.testing.assert_allclose(pm.joints[fingers[0]], traj.q[:, traj.joint_names.index(fingers[0])])
    with pytest.raises(ValidationError, match="first"):
        emb.posed_model(kind_trajectory("so100"))


def test_nearest_frames() -> None:
    traj_t = np.array([0.0, 0.1, 0.2, 0.3])
    clock = np.array([-1.0, 0.0, 0.04, 0.06, 0.149, 0.151, 0.3, 5.0])
    np.testing.assert_array_equal(nearest_frames(clock, traj_t), [0, 0, 0, 1, 1, 2, 3, 3])
    np.testing.assert_array_equal(nearest_frames(np.array([0.0, 2.0]), np.array([1.0])), [0, 0])


@pytest.mark.parametrize("arm", ["ur5e", "xarm7"])
def test_composed_gripper_drawn_on_the_flange_up_to_the_tcp(arm: str) -> None:
    """A gripper the simulator composes (not in the arm's file) is drawn on the flange: its fingers reach the TCP the
    arm's spec puts at the fingertips (the UR5e was drawn ending at its flange, 126-129 mm short of the hand), and
    the finger column opens and closes it."""
    import dataclasses

    from rwsdk_viewer.loading import robot_visual

    emb = rwsdk.get_embodiment(arm)
    traj = kind_trajectory(arm)
    visual = robot_visual(emb, traj)
    assert visual.gripper is not None and visual.gripper[0] == emb.model.ee_frame
    n_grip = len(visual.gripper[1].parts)
    assert n_grip >= 3 and all(p.name.startswith("gripper/") for p in visual.parts[-n_grip:])
    k = traj.num_frames // 2
    poses = visual.poses(k)[-n_grip:]
    verts = np.concatenate([(T[:3, :3] @ p.vertices.T).T + T[:3, 3] for T, p in zip(poses, visual.parts[-n_grip:])])
    tcp = traj.ee_poses[k]
    flange = visual.frame_pose(k, emb.model.ee_frame)
    axis = tcp[:3, 2]  # the TCP's approach axis
    reach = (verts - flange[:3, 3]) @ axis
    depth = float((tcp[:3, 3] - flange[:3, 3]) @ axis)
    assert depth > 0.1  # the TCP is well beyond the flange: what an arm drawn without its gripper misses
    assert reach.max() == pytest.approx(depth, abs=0.03), "the fingers end at the TCP"
    near = np.linalg.norm(verts - tcp[:3, 3], axis=1).min()
    assert near < 0.03
    # the finger column moves the fingers: fully open vs fully closed
    col = traj.joint_names.index(emb.spec.gripper.joints[0])
    q_open, q_closed = traj.q.copy(), traj.q.copy()
    q_open[:, col], q_closed[:, col] = emb.spec.gripper.open[0], emb.spec.gripper.closed[0]
    opened = robot_visual(emb, dataclasses.replace(traj, q=q_open)).poses(k)[-n_grip:]
    closed = robot_visual(emb, dataclasses.replace(traj, q=q_closed)).poses(k)[-n_grip:]
    assert np.abs(opened[:, :3, 3] - closed[:, :3, 3]).max() > 0.005
