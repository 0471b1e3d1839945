"""GraspAction -> joint trajectory: round trips, unreachable and invalid frames, gripper columns, placement."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import rwsdk
from rwsdk.conventions import pose_errors
from rwsdk.embodiments.arm import ArmEmbodiment
from rwsdk.errors import FrameMismatchError
from rwsdk.ik import solve_sequence

from arms_helpers import ROBOTS, down_pose, embodiment, grasp_from_poses, smooth_joint_path

CASES = [(r, s) for r in ROBOTS for s in ("right", "left")]


@pytest.mark.parametrize(("rid", "side"), CASES, ids=[f"{r}-{s}" for r, s in CASES])
def test_fk_retarget_fk_round_trip(rid: str, side: str) -> None:
    arm = embodiment(rid)
    m = arm.model
    rng = np.random.default_rng(11 if side == "right" else 12)
    Q = smooth_joint_path(arm, rng, frames=60)
    targets = m.fk_batch(Q)
    traj = arm.retarget_actions(grasp_from_poses(targets, side=side))
    n = arm.spec.dof
    assert traj.joint_names == arm.spec.joints + arm.spec.gripper.joints
    assert traj.converged.all()
    pos, rot = pose_errors(m.fk_batch(traj.q[:, :n]), targets)  # independent of the solver's own residuals
    assert pos.max() < 1e-4 and rot.max() < 1e-3
    assert np.allclose(traj.pos_residual, pos) and np.allclose(traj.rot_residual, rot)
    assert np.allclose(traj.ee_poses, m.fk_batch(traj.q[:, :n]))
    assert not traj.limit_violation.any() and m.within_limits(traj.q[:, :n]).all()
    assert traj.metadata["backend"] == "builtin" and traj.metadata["model_source"].startswith(arm.spec.model.wheel)
    dq = np.abs(np.diff(traj.q[:, :n], axis=0)).max(axis=0)
    assert np.all(dq <= m.velocity_limit / 30 + 1e-9)


def test_unreachable_targets_are_flagged(arm: ArmEmbodiment) -> None:
    """A path from the object to 3 m away: far frames not converged with their residual, limits kept."""
    T = 40
    s = np.linspace(0.0, 1.0, T)
    poses = np.stack([down_pose(np.array([0.0, 3.0 * x, 0.1])) for x in s])
    traj = arm.retarget_actions(grasp_from_poses(poses))
    far = s * 3.0 > 2.0
    assert not traj.converged[far].any()
    assert (traj.pos_residual[far] > 0.5).all()
    assert traj.converged[0]
    assert not traj.limit_violation.any()
    assert arm.model.within_limits(traj.q[:, : arm.spec.dof]).all()
    assert np.isfinite(traj.q).all()


def test_invalid_frames_hold_the_previous_solution(arm: ArmEmbodiment) -> None:
    m = arm.model
    Q = smooth_joint_path(arm, np.random.default_rng(21), frames=30)
    poses = m.fk_batch(Q)
    valid = np.ones(30, bool)
    valid[[0, 1, 10, 11, 12, 29]] = False
    poses[~valid] = np.nan
    closure = np.linspace(0, 1, 30)
    closure[~valid] = np.nan
    g = rwsdk.GraspAction(side="right", timestamps=np.arange(30) / 30, ee_poses=poses, closure=closure, valid=valid)
    traj = arm.retarget_actions(g)
    assert not traj.converged[~valid].any() and traj.converged[valid].all()
    assert np.isnan(traj.pos_residual[~valid]).all() and np.isnan(traj.rot_residual[~valid]).all()
    for t, h in ((10, 9), (11, 9), (12, 9), (29, 28), (0, 2), (1, 2)):
        assert np.array_equal(traj.q[t], traj.q[h]), f"frame {t} should hold frame {h}"
        assert traj.gripper[t] == traj.gripper[h]


def test_gripper_mapping_open_and_closed(arm: ArmEmbodiment) -> None:
    g = arm.spec.gripper
    q = g.joint_values(np.array([0.0, 0.5, 1.0]))
    assert np.allclose(q[0], g.open) and np.allclose(q[2], g.closed) and np.allclose(q[1], 0.5 * (g.open + g.closed))
    assert not np.allclose(g.open, g.closed)
    poses = np.stack([arm.model.fk(arm.spec.home)] * 3)
    traj = arm.retarget_actions(
        rwsdk.GraspAction(side="right", timestamps=np.arange(3) / 30, ee_poses=poses, closure=[0.0, 0.5, 1.0])
    )
    assert np.allclose(traj.q[:, arm.spec.dof :], q) and np.allclose(traj.gripper, [0, 0.5, 1])


def test_modelled_finger_values_are_inside_the_file_limits(arm: ArmEmbodiment) -> None:
    if not arm.spec.gripper.in_model:
        pytest.skip(f"{arm.name}: the {arm.spec.gripper.name} fingers are not in the model file (TCP offset + stroke declared)")
    import pinocchio as pin

    from rwsdk.embodiments.model_source import resolve

    path, _ = resolve(arm.spec.model)
    full = pin.buildModelFromUrdf(str(path))
    for i, name in enumerate(arm.spec.gripper.joints):
        k = full.idx_qs[full.getJointId(name)]
        lo, hi = full.lowerPositionLimit[k], full.upperPositionLimit[k]
        for v in (arm.spec.gripper.open[i], arm.spec.gripper.closed[i]):
            assert lo - 1e-9 <= v <= hi + 1e-9, f"{name} = {v} outside [{lo}, {hi}]"


def test_closure_outside_unit_interval_is_rejected(arm: ArmEmbodiment) -> None:
    with pytest.raises(rwsdk.errors.ValidationError, match="closure"):
        arm.spec.gripper.joint_values(np.array([0.2, 1.3]))


def test_base_placement_reaches_a_box_around_the_object(arm: ArmEmbodiment) -> None:
    """Origin and the corners / edge and face centres of the spec's reach box, straight-down approach."""
    h = arm.spec.base.reach_box / 2
    pts = [np.array(p) for p in itertools.product((-h, 0.0, h), repeat=3)]
    for yaw in (0.0, np.pi / 2):
        targets = np.stack([down_pose(p, yaw) for p in pts])
        res = solve_sequence(arm.model, targets, q_init=arm.spec.home, options=arm.ik_options())
        res.check()
        missed = [tuple(np.round(pts[i], 2)) for i in np.flatnonzero(~res.converged)]
        assert not missed, f"{arm.name} (yaw {yaw:.2f}) misses {missed}"
    # the object sits on the table, in front of the base
    assert arm.spec.base.table_z < 0 < -arm.spec.base.pose[1, 3]


def test_the_large_arms_reach_a_20cm_box() -> None:
    small = [r for r in ROBOTS if embodiment(r).spec.base.reach_box < 0.2]
    assert small == ["so100"]


def test_non_canonical_grasp_is_refused() -> None:
    arm = embodiment("panda")
    g = rwsdk.GraspAction(side="right", timestamps=[0.0], ee_poses=np.eye(4)[None], closure=[0.0], frame="world")
    with pytest.raises(FrameMismatchError, match="canonical"):
        arm.retarget_actions(g)


BACKEND_CASES = [(r, b) for r in ("panda", "kinova_gen3") for b in ("builtin", "pink", "mink", "placo")]


@pytest.mark.parametrize(("rid", "backend"), BACKEND_CASES, ids=[f"{r}-{b}" for r, b in BACKEND_CASES])
def test_every_installed_backend_round_trips(rid: str, backend: str) -> None:
    from rwsdk.ik import available_backends

    info = available_backends()[backend]
    arm = embodiment(rid)
    if not info.installed:
        pytest.skip(f"IK backend {backend} is not installed")
    if arm.spec.model.format not in info.formats:
        pytest.skip(f"IK backend {backend} does not read {arm.spec.model.format} models ({rid})")
    m = arm.model
    Q = smooth_joint_path(arm, np.random.default_rng(31), frames=20)
    targets = m.fk_batch(Q)
    traj = arm.retarget_actions(grasp_from_poses(targets), ik_backend=backend)
    pos, rot = pose_errors(m.fk_batch(traj.q[:, : arm.spec.dof]), targets)
    assert np.allclose(traj.pos_residual, pos) and np.allclose(traj.rot_residual, rot)
    assert np.array_equal(traj.converged, (pos < 1e-4) & (rot < 1e-3))
    assert traj.converged.mean() >= 0.9
    assert not traj.limit_violation.any() and traj.metadata["backend"] == backend


def test_hold_indices_and_anchor_choice() -> None:
    from rwsdk.embodiments.arm.anchored import choose_anchor
    from rwsdk.embodiments.arm.holds import hold_indices

    assert hold_indices(np.array([False, True, False, False, True])).tolist() == [1, 1, 1, 1, 4]
    assert hold_indices(np.array([False, False])).tolist() == [0, 0]
    poses = np.stack([down_pose(np.array([0.0, y, 0.0])) for y in (-0.3, -0.1, 0.05, 0.0, 0.2)])
    assert choose_anchor(poses, np.ones(5, bool)) == 3
    assert choose_anchor(poses, np.array([True, True, True, False, True])) == 2


def test_approach_from_the_robot_side_does_not_spoil_the_grasp(arm: ArmEmbodiment) -> None:
    """Start right above the base (where the human stood), reach the object, lift: the grasp and lift
    frames converge (anchored solve), every frame respects the velocity limits."""
    base = arm.spec.base.pose[:3, 3]
    start = np.array([0.0, base[1] + 0.05, 0.15])
    s = 0.5 - 0.5 * np.cos(np.linspace(0, np.pi, 45))
    reach = [start + x * (np.zeros(3) - start) for x in s]
    lift = [np.array([0.0, 0.0, 0.04 * x]) for x in s[:20]]
    poses = np.stack([down_pose(p) for p in [*reach, *lift]])
    dt = 1 / 15
    traj = arm.retarget_actions(grasp_from_poses(poses, dt=dt))
    assert traj.metadata["anchor_frame"] == 44
    assert traj.converged[44:].all()
    n = arm.spec.dof
    dq = np.abs(np.diff(traj.q[:, :n], axis=0))
    assert (dq <= arm.model.velocity_limit * dt + 1e-9).all()
    assert not traj.limit_violation.any()


def test_bad_anchor_is_rejected() -> None:
    arm = embodiment("panda")
    g = grasp_from_poses(np.stack([arm.model.fk(arm.spec.home)] * 3))
    with pytest.raises(rwsdk.errors.ValidationError, match="anchor"):
        arm.retarget_actions(g, anchor=5)
