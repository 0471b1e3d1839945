"""Humanoids and dexterous hands replay kinematically: the embodiment poses its own model file (PosedModel),
MuJoCo's kinematics agree with Pinocchio's, and `rwsdk render` shows the robot; physics mode and foreign
trajectories are typed errors."""

from __future__ import annotations

import functools
from pathlib import Path

import mujoco
import numpy as np
import pytest
from mujoco_testlib import render_in_subprocess, simulator

import rwsdk
from rwsdk.errors import ValidationError
from rwsdk.kinematics.posed import PosedModel

BVH = Path(__file__).resolve().parents[3] / "tests" / "data" / "bvh_cmu" / "131_01.bvh"


@functools.cache
def walk() -> rwsdk.HOIDemo:
    demo = rwsdk.load_demo(BVH)
    return demo if demo.frame == "canonical" else rwsdk.canonicalize(demo)[0]


@functools.cache
def humanoid_trajectory(name: str) -> rwsdk.RobotTrajectory:
    return rwsdk.get_embodiment(name).retarget(walk())


@pytest.mark.parametrize("name", ["g1", "h1", "talos"])
def test_a_humanoid_replays_kinematically_where_its_own_kinematics_put_it(name: str) -> None:
    traj = humanoid_trajectory(name)
    sim = simulator()
    rep = sim.replay(rwsdk.get_embodiment(name), traj)
    assert rep.mode == "kinematic" and rep.success, rep.reason
    assert rep.frames == traj.num_frames == walk().num_frames
    assert rep.ee_error_max < 1e-9  # base, torso and feet: MuJoCo's FK of the model file = Pinocchio's
    assert sim.last_scene.cameras == ("third_person", "side")


@pytest.mark.parametrize("name", ["allegro-right", "inspire-right", "shadow-right"])
def test_a_dexterous_hand_replays_kinematically_at_its_palm_poses(name: str) -> None:
    demo = rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=0))[0]
    hand = rwsdk.get_embodiment(name)
    traj = hand.retarget(demo)
    rep = simulator().replay(hand, traj, demo)
    assert rep.mode == "kinematic" and rep.success, rep.reason
    assert rep.ee_error_max < 1e-9  # the fingers' last links: MuJoCo's FK of the model file = Pinocchio's
    sc = _last_scene(hand, traj, demo)
    m, d = sc.model, sc.data
    box = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "obj_box")
    assert box >= 0 and m.body_mocapid[box] >= 0  # the demo's object is shown where it was recorded
    np.testing.assert_allclose(d.mocap_pos[m.body_mocapid[box]], demo.object("box").poses[-1][:3, 3], atol=1e-12)
    no_palm = rwsdk.RobotTrajectory(embodiment=name, joint_names=traj.joint_names, timestamps=traj.timestamps, q=traj.q)
    with pytest.raises(ValidationError, match="palm poses"):
        hand.posed_model(no_palm)


def _last_scene(hand, traj, demo):
    sim = simulator()
    sim.replay(hand, traj, demo)
    return sim.last_scene


def test_physics_mode_and_a_foreign_trajectory_are_typed_errors() -> None:
    sim, g1 = simulator(), rwsdk.get_embodiment("g1")
    with pytest.raises(ValidationError, match="kinematic"):
        sim.replay(g1, humanoid_trajectory("g1"), mode="physics")
    with pytest.raises(ValidationError, match="g1 columns"):
        g1.posed_model(humanoid_trajectory("h1"))


def test_posed_model_rejects_bad_arrays(tmp_path: Path) -> None:
    poses = np.tile(np.eye(4), (3, 1, 1))
    PosedModel("x", tmp_path / "r.urdf", "urdf", (), poses, {"j": np.zeros(3)}, {"l": np.zeros((3, 3))})
    bad = poses.copy()
    bad[1, 0, 3] = np.nan
    with pytest.raises(ValidationError, match="root_poses"):
        PosedModel("x", tmp_path / "r.urdf", "urdf", (), bad, {}, {})
    with pytest.raises(ValidationError, match=r"joints\['j'\]"):
        PosedModel("x", tmp_path / "r.urdf", "urdf", (), poses, {"j": np.zeros(2)}, {})
    with pytest.raises(ValidationError, match="source_format"):
        PosedModel("x", tmp_path / "r.sdf", "sdf", (), poses, {}, {})


def test_render_shows_a_walking_humanoid(tmp_path: Path) -> None:
    iio = pytest.importorskip("imageio.v2", reason="imageio (rwsdk-mujoco[render]) is not installed")
    pytest.importorskip("imageio_ffmpeg", reason="imageio-ffmpeg (rwsdk-mujoco[render]) is not installed")
    full = humanoid_trajectory("g1")
    keep = slice(0, 600, 20)  # every 20th frame of the first 5 s: 30 frames at 6 fps (software GL draws G1 slowly)
    times = full.timestamps[keep]  # source_time: which demo frame each kept frame plays (the demo panel follows it)
    traj = rwsdk.RobotTrajectory(
        embodiment="g1", joint_names=full.joint_names, timestamps=times, q=full.q[keep], metadata={"source_time": times.tolist()}
    )
    path = tmp_path / "g1.npz"
    rwsdk.save(traj, path)
    out = tmp_path / "g1.mp4"
    argv = [str(path), "--demo", str(BVH), "--out", str(out), "--gl", "egl", "--width", "160", "--height", "128", "--no-progress"]
    proc = render_in_subprocess(argv)
    assert "kinematic replay, success=True" in proc.stdout
    frames = np.stack(list(iio.get_reader(str(out)).iter_data())).astype(float)
    assert len(frames) >= traj.num_frames - 1 and frames.shape[1:] == (128, 3 * 160, 3)  # demo | third-person | side
    assert frames.std(axis=0).mean() > 1.0  # the robot moves
    human = frames[:, :, :160]
    blue = (human[..., 2] > human[..., 0] + 40) & (human[..., 2] > 120)
    assert (blue.sum(axis=(1, 2)) > 20).all()  # the mocap skeleton's joints are drawn in the demo panel
    for panel in (frames[:, :, 160:320], frames[:, :, 320:]):  # both cameras keep the walking robot framed
        floor = np.median(panel[:, -10:].reshape(-1, 3), axis=0)
        robot = (np.abs(panel - floor).max(axis=-1) > 40) & (panel.sum(axis=-1) > 60)  # neither floor nor black sky
        share = robot.mean(axis=(1, 2))
        assert (share > 0.005).all() and (share < 0.5).all(), share  # in view every frame, not a close-up
        cols = np.array([np.flatnonzero(r.any(axis=0)).mean() for r in robot]) / 160
        assert ((cols > 0.25) & (cols < 0.75)).all(), cols  # and near the middle while it walks


def test_links_off_the_embodiments_kinematics_fail_the_replay() -> None:
    import dataclasses

    g1 = rwsdk.get_embodiment("g1")

    class OffByACentimetre:  # an embodiment whose FK disagrees with its model file from frame 10 on
        name = "g1"
        capabilities = frozenset({"posed_model"})

        def posed_model(self, trajectory):
            pm = g1.posed_model(trajectory)
            links = {n: v.copy() for n, v in pm.links.items()}
            links["pelvis"][10:, 0] += 0.01
            return dataclasses.replace(pm, links=links)

    rep = simulator().replay(OffByACentimetre(), humanoid_trajectory("g1"))
    assert not rep.success and rep.failure_frame == 10
    assert "simulated links off" in rep.reason and rep.ee_error_max == pytest.approx(0.01, abs=1e-9)
