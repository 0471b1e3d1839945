"""5-DoF arms: the pan-plane orientation task and the per-demo base placement (SO-100)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

import rwsdk
from rwsdk.embodiments.arm.pan_plane import pan_plane_geometry, project_targets
from rwsdk.embodiments.spec import load_spec
from rwsdk.errors import FileFormatError, ValidationError
from rwsdk_arms import robots_dir

from arms_helpers import embodiment, grasp_from_poses, smooth_joint_path


def _demo_grasp(seed: int) -> rwsdk.GraspAction:
    demo = rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=seed))[0]
    return rwsdk.get_plugin("estimator", "robowheel_grasp").estimate(demo, side="right")


def test_so100_geometry_is_read_from_its_chain() -> None:
    arm = embodiment("so100")
    plane = arm.pan_plane()
    assert plane is not None
    np.testing.assert_allclose(plane.axis, [0.0, 0.0, 1.0], atol=1e-5)  # the pan joint turns about the vertical
    assert abs(plane.offset) < 1e-6  # the flex chain is centred on the pan axis
    assert np.linalg.norm(plane.roll_point) == pytest.approx(0.033, abs=1e-6)  # TCP midway across the jaw gap


def test_a_7_dof_arm_is_not_a_pan_plane_arm() -> None:
    panda = embodiment("panda")
    with pytest.raises(ValidationError, match="5 revolute"):
        pan_plane_geometry(panda.model, panda.spec.home, "panda")


@pytest.mark.parametrize("anchored", [False, True], ids=["nearest", "anchored"])
def test_realisable_targets_are_left_unchanged(anchored: bool) -> None:
    arm = embodiment("so100")
    Q = smooth_joint_path(arm, np.random.default_rng(5), frames=40)
    targets = arm.model.fk_batch(Q)
    out, angle = project_targets(targets, np.ones(len(targets), bool), arm.pan_plane(), 10 if anchored else None)
    np.testing.assert_allclose(out, targets, atol=1e-9)
    assert np.nanmax(angle) < 1e-6


def test_demo_targets_become_realisable_and_keep_the_box_upright() -> None:
    arm = embodiment("so100")
    grasp = _demo_grasp(2)
    traj = arm.retarget_actions(grasp)
    closed = np.asarray(grasp.closure) >= 0.5
    assert traj.converged[closed].mean() > 0.9  # was 0 % with the 6-D task on the human's orientation
    assert traj.metadata["orientation_task"] == "pan_plane"
    assert traj.metadata["orientation_dropped_max_rad"] > 0.1  # the human's wrist tilt the arm cannot follow
    # every held frame's TCP orientation is the grasp frame's turned about the vertical: an upright box stays upright
    k0 = int(np.flatnonzero(closed)[0])
    for k in np.flatnonzero(closed & traj.converged):
        rel = traj.ee_poses[k, :3, :3] @ traj.ee_poses[k0, :3, :3].T
        assert rel[2, 2] > np.cos(0.02)


def test_the_base_turns_about_the_object_when_the_place_is_out_of_reach() -> None:
    arm = embodiment("so100")
    grasp = _demo_grasp(1)  # this demo places the box where the nominal base stands
    model, yaw = arm.placed_model(grasp)
    assert abs(yaw) > 0.2
    traj = arm.retarget_actions(grasp)
    assert traj.metadata["base_yaw_rad"] == pytest.approx(yaw)
    np.testing.assert_allclose(np.array(traj.metadata["base_pose"]), model.base_pose)
    closed = np.asarray(grasp.closure) >= 0.5
    reach = np.linalg.norm(traj.targets[closed, :2, 3] - model.base_pose[:2, 3], axis=1)
    assert reach.min() >= arm.spec.base.keep_out  # the box never enters the base footprint


def test_a_demo_reachable_from_the_spec_base_keeps_it() -> None:
    ur5e = embodiment("ur5e")
    assert ur5e.spec.base.placement == "around_object"
    model, yaw = ur5e.placed_model(grasp_from_poses(ur5e.model.fk_batch(np.tile(ur5e.spec.home, (3, 1)))))
    assert yaw == 0.0 and model is ur5e.model


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('orientation = "pan_plane"', 'orientation = "wrist"', r"\[kinematics\].orientation"),
        ('placement = "around_object"', 'placement = "anywhere"', r"\[base\].placement"),
        ("keep_out = 0.11", "keep_out = -0.1", r"\[base\].keep_out"),
        ("in_model = true", 'in_model = true\nsim_grasp = "glue"', r"\[gripper\].sim_grasp"),
    ],
    ids=["orientation", "placement", "keep_out", "sim_grasp"],
)
def test_bad_5dof_keys_are_named(tmp_path: Path, old: str, new: str, message: str) -> None:
    d = tmp_path / "so100"
    shutil.copytree(robots_dir() / "so100", d)
    text = (d / "spec.toml").read_text()
    assert old in text
    (d / "spec.toml").write_text(text.replace(old, new, 1))
    with pytest.raises(FileFormatError, match=message):
        load_spec(d)


def test_a_declared_weld_grasp_needs_its_reason(tmp_path: Path) -> None:
    d = tmp_path / "so100"
    shutil.copytree(robots_dir() / "so100", d)
    text = (d / "spec.toml").read_text()
    assert "sim_grasp" not in text  # the SO-100 holds the box physically ([sim]); declare a weld without its reason
    (d / "spec.toml").write_text(text.replace("in_model = true", 'in_model = true\nsim_grasp = "weld"', 1))
    with pytest.raises(FileFormatError, match="sim_grasp_reason"):
        load_spec(d)
