"""RobotVisual: the viewer's robot meshes sit where the embodiment's kinematics put them."""

from __future__ import annotations

import numpy as np
import pytest
from rwsdk_viewer.app import nearest_frames
from rwsdk_viewer.robot_visual import RobotVisual

import rwsdk
from rwsdk.errors import ValidationError

pytest.importorskip("pinocchio")


@pytest.mark.parametrize("arm", ["panda", "ur5e", "so100"])  # URDF, MJCF, URDF with a mesh-only gripper
def test_visual_model_agrees_with_embodiment_fk(arm: str) -> None:
    model = rwsdk.get_embodiment(arm).model
    visual = RobotVisual(model)
    assert len(visual.parts) >= 5
    assert all(p.vertices.ndim == 2 and p.vertices.shape[1] == 3 and len(p.faces) > 0 for p in visual.parts)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(model.lower, model.upper)
        tcp = visual.frame_pose(q, model.ee_frame) @ model.tcp_offset
        np.testing.assert_allclose(tcp, model.fk(q), atol=1e-9)


def test_parts_move_with_q_and_base_is_applied() -> None:
    model = rwsdk.get_embodiment("panda").model
    visual = RobotVisual(model)
    q0 = model.neutral()
    p0 = visual.poses(q0)
    q1 = q0.copy()
    q1[0] += 0.5  # the first joint turns everything after the base
    p1 = visual.poses(q1)
    moved = np.linalg.norm(p1[:, :3, 3] - p0[:, :3, 3], axis=1) > 1e-6
    assert moved.any() and not moved.all()  # the base link stays put
    base = np.asarray(model.base_pose)
    still = p0[~moved]
    # the parts that do not move are at the base placement (their link is the root link)
    assert np.min(np.linalg.norm(still[:, :3, 3] - base[:3, 3], axis=1)) < 0.2


def test_a_trajectory_base_pose_moves_every_part() -> None:
    """A trajectory retargeted with a per-demo base placement (metadata["base_pose"]) is drawn at that base."""
    model = rwsdk.get_embodiment("so100").model
    T = np.eye(4)
    T[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]  # 90 deg about z
    T[:3, 3] = [0.3, -0.2, 0.05]
    q = model.neutral()
    default, placed = RobotVisual(model).poses(q), RobotVisual(model, T).poses(q)
    expected = T @ np.linalg.inv(np.asarray(model.base_pose)) @ default
    np.testing.assert_allclose(placed, expected, atol=1e-9)
    with pytest.raises(ValidationError, match="base_pose"):
        RobotVisual(model, np.eye(3))


def test_trajectory_joints_include_gripper_fingers() -> None:
    from viewer_testlib import trajectory

    traj = trajectory("panda")
    model = rwsdk.get_embodiment("panda").model
    visual = RobotVisual(model)
    index = visual.joint_index(traj.joint_names)
    assert index[0] == len(index[1]) == len(traj.joint_names) > model.nq  # the fingers are drawn too
    poses = visual.poses(traj.q[0], index)
    assert poses.shape == (len(visual.parts), 4, 4) and np.isfinite(poses).all()
    with pytest.raises(ValidationError, match="joint vector"):
        visual.poses(traj.q[0][:-1], index)
    with pytest.warns(UserWarning, match="no_such_joint"):
        n, cols, _ = visual.joint_index(("panda_joint1", "no_such_joint"))
    assert (n, cols) == (2, [0])


def test_nearest_frames() -> None:
    traj_t = np.array([0.0, 0.1, 0.2, 0.3])
    clock = np.array([-1.0, 0.0, 0.04, 0.06, 0.149, 0.151, 0.3, 5.0])
    np.testing.assert_array_equal(nearest_frames(clock, traj_t), [0, 0, 0, 1, 1, 2, 3, 3])
    np.testing.assert_array_equal(nearest_frames(np.array([0.0, 2.0]), np.array([1.0])), [0, 0])
