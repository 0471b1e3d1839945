"""Whole-body retargeting of the real CMU BVH walk (131_01, 994 frames, 120 Hz) to every humanoid."""

from __future__ import annotations

import numpy as np
import pytest

import rwsdk
from rwsdk.embodiments.humanoid.metrics import forward_points

from humanoid_helpers import HUMANOIDS, cmu_demo, cmu_trajectory, embodiment

# Measured bounds per robot (see docs/embodiments/humanoids.md): largest sole-centre step within a
# contact phase [m], deepest sole corner [m], mean keypoint error [m]. The lock holds the sole centre
# (x, y) and the lowest corner on the floor, so H1's feet (no ankle roll joint: they cannot always lie
# flat) rest on an edge without sliding (largest step 10.2 mm when the lock held the ankle frame, 5.0 mm now).
# Self-collision avoidance costs keypoint accuracy where the human's arms pass where the robot's hips
# or torso are (Talos most: 37.1 mm without avoidance, 40.9 mm with).
BOUNDS = {"g1": (0.005, 0.006, 0.025), "talos": (0.004, 0.003, 0.05), "h1": (0.008, 0.003, 0.05)}
# Frames (of 994) where coal finds a self-collision on the model's own meshes (measured 0 / 76 / 121;
# without avoidance, self_collision_weight = 0: 440 / 864 / 498). Talos': its knees and ankles where the
# human's legs cross (the feet are locked where the human's are); H1's: its two hip yaw links, which already
# nearly touch at the standing posture, so the sphere proxies leave them out.
SELF_COLLISION_FRAMES = {"g1": 10, "talos": 110, "h1": 180}
# Regression pins, not derived bounds: the keypoint errors [m] measured on this walk (2026-12-24, commit e84f536:
# mean / max over frames and points). Nothing physical sets them (the robots' proportions differ from the
# subject's); a change that makes one more than PIN_SLACK worse fails, then re-measure and say why it changed.
KEYPOINT_ERROR_PINS = {"g1": (0.01737, 0.2306), "talos": (0.03970, 0.1973), "h1": (0.04259, 0.3798)}
PIN_SLACK = 1.10


def _configs(rid: str, traj: rwsdk.RobotTrajectory) -> np.ndarray:
    from rwsdk.embodiments.humanoid.model import configurations

    return configurations(embodiment(rid).model, traj.q)


@pytest.mark.parametrize("rid", HUMANOIDS)
def test_trajectory_shape_limits_and_residuals(rid: str) -> None:
    emb, traj = embodiment(rid), cmu_trajectory(rid)
    demo = cmu_demo()
    assert traj.num_frames == demo.num_frames == 994
    lo, hi = emb.joint_limits()
    dof = emb.info()["dof"]
    assert len(lo) == dof and traj.q.shape == (994, dof + 7)
    assert traj.joint_names[dof:] == tuple(traj.metadata["base_columns"])
    assert (traj.q[:, :dof] >= lo - 1e-9).all() and (traj.q[:, :dof] <= hi + 1e-9).all()
    assert not traj.limit_violation.any()
    np.testing.assert_allclose(np.linalg.norm(traj.q[:, -4:], axis=1), 1.0, atol=1e-9)
    assert np.isfinite(traj.pos_residual).all() and (traj.pos_residual >= 0).all()
    m = traj.metadata["humanoid_metrics"]
    assert m["keypoint_error_mean_m"] == pytest.approx(traj.pos_residual.mean(), rel=1e-9)
    assert m["keypoint_error_mean_m"] < BOUNDS[rid][2]
    pin_mean, pin_max = KEYPOINT_ERROR_PINS[rid]
    assert m["keypoint_error_mean_m"] <= PIN_SLACK * pin_mean, (m["keypoint_error_mean_m"], "regression pin", pin_mean)
    assert m["keypoint_error_max_m"] <= PIN_SLACK * pin_max, (m["keypoint_error_max_m"], "regression pin", pin_max)
    assert np.median(traj.pos_residual) < BOUNDS[rid][2]


@pytest.mark.parametrize("rid", HUMANOIDS)
def test_feet_do_not_slide_or_penetrate(rid: str) -> None:
    """Recomputed here by forward kinematics, independently of the reported metrics."""
    emb, traj = embodiment(rid), cmu_trajectory(rid)
    _, corners, soles = forward_points(emb.model, _configs(rid, traj))
    contact = np.array(traj.metadata["contact"])
    assert contact.shape == (2, 994) and contact.sum(axis=1).min() > 200  # a walk: each foot down a lot
    for side in (0, 1):
        both = contact[side][1:] & contact[side][:-1]
        step = np.linalg.norm(np.diff(soles[:, side, :2], axis=0), axis=-1)[both]
        assert step.max() < BOUNDS[rid][0], f"{rid} foot {side} slides {step.max():.4f} m in one contact frame"
    floor = traj.metadata["floor_z"]
    assert abs(floor) < 0.05  # the BVH floor, near the canonical origin's height (the lowest joint at frame 0)
    assert corners[..., 2].min() > floor - BOUNDS[rid][1]
    m = traj.metadata["humanoid_metrics"]
    assert m["max_ground_penetration_m"] == pytest.approx(max(0.0, floor - corners[..., 2].min()), abs=1e-9)
    assert m["foot_sliding_m_per_contact_frame"] < 0.001


@pytest.mark.parametrize("rid", HUMANOIDS)
def test_root_is_sensible(rid: str) -> None:
    """The base stays upright-ish, above the floor, and travels the walk in robot proportions."""
    from scipy.spatial.transform import Rotation

    traj = cmu_trajectory(rid)
    base = traj.q[:, -7:]
    R = Rotation.from_quat(base[:, 3:], scalar_first=True).as_matrix()
    assert (R[:, 2, 2] > 0.5).all()  # base z axis within 60 deg of up
    assert (base[:, 2] - traj.metadata["floor_z"] > 0.15).all()
    human = cmu_demo().body.joint("Hips")
    s = traj.metadata["scales"]["leg"]
    travel_h = np.linalg.norm(human[-1, :2] - human[0, :2])
    travel_r = np.linalg.norm(base[-1, :2] - base[0, :2])
    assert travel_r == pytest.approx(s * travel_h, rel=0.15)


# Frames solved by the fresh-start fallback may jump past the velocity limits (measured 3 / 5 / 15 of
# 994); holding them to the velocity window instead makes the feet slide up to 2 cm and lets a limb
# stuck in a bad posture recover only over tens of frames (Talos: 0.5 m mean error at frame 568).
VELOCITY_JUMPS = {"g1": 6, "talos": 10, "h1": 25}


@pytest.mark.parametrize("rid", HUMANOIDS)
def test_joint_velocity_limits_hold_except_on_fallback_frames(rid: str) -> None:
    emb, traj = embodiment(rid), cmu_trajectory(rid)
    dof = emb.info()["dof"]
    speed = np.abs(np.diff(traj.q[:, :dof], axis=0)) / np.diff(traj.timestamps)[:, None]
    over = (speed > emb.model.velocity * (1 + 1e-6) + 1e-9).any(axis=1)
    assert over.sum() <= VELOCITY_JUMPS[rid]


@pytest.mark.parametrize("rid", HUMANOIDS)
def test_self_collision_is_avoided(rid: str) -> None:
    traj = cmu_trajectory(rid)
    assert traj.self_collision is not None
    assert traj.metadata["humanoid_metrics"]["self_collision_frames"] == int(traj.self_collision.sum())
    assert traj.self_collision.sum() <= SELF_COLLISION_FRAMES[rid]


def test_self_collision_rows_change_the_solution() -> None:
    """The avoidance is what removes the collisions: off, the same walk collides on many frames."""
    off = embodiment("g1").retarget(cmu_demo(), self_collision_weight=0.0)
    assert off.self_collision.sum() > 10 * max(1, cmu_trajectory("g1").self_collision.sum())


def test_retarget_is_deterministic() -> None:
    emb = embodiment("g1")
    a = emb.retarget(cmu_demo())
    b = cmu_trajectory("g1")
    np.testing.assert_array_equal(a.q, b.q)


def test_cli_reports_humanoid_metrics(tmp_path) -> None:
    from rwsdk.cli.main import main

    from humanoid_helpers import CMU_BVH

    code = main(["retarget", str(CMU_BVH), "--embodiment", "g1", "--out", str(tmp_path), "--json"])
    assert code == 0
    import json

    doc = json.loads((tmp_path / "report.json").read_text())
    assert doc["embodiment"] == "g1"
    hm = doc["humanoid_metrics"]
    assert hm["foot_sliding_max_m"] < BOUNDS["g1"][0] and hm["self_collision_frames"] == int(
        cmu_trajectory("g1").self_collision.sum()
    )
    saved = rwsdk.load_trajectory(tmp_path / "g1" / "trajectory.npz")
    np.testing.assert_allclose(saved.q, cmu_trajectory("g1").q, atol=1e-12)


def test_world_frame_demo_is_rejected() -> None:
    from rwsdk.errors import FrameMismatchError

    from humanoid_helpers import CMU_BVH

    with pytest.raises(FrameMismatchError):
        embodiment("g1").retarget(rwsdk.load_demo(CMU_BVH, reader="bvh"))
