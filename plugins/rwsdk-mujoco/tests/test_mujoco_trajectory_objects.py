"""A trajectory's own objects (RobotTrajectory.objects) are in the kinematic replay and the render: mocap bodies from
their meshes, posed per trajectory frame, not where the human demo had them."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import mujoco
import numpy as np
import pytest
import trimesh
from mujoco_testlib import render_in_subprocess, simulator

import rwsdk
from rwsdk.conventions import make_pose

FRAMES = 12


def standing_walk(tmp_path: Path) -> rwsdk.RobotTrajectory:
    """G1 at its zero posture gliding 4 cm a frame along x, a 0.3 m box held 0.35 m in front of its pelvis (turning
    about z): a carry whose box moves with the robot."""
    g1 = rwsdk.get_embodiment("g1")
    names = g1.joint_names
    q = np.zeros((FRAMES, len(names)))
    base = {n: names.index(f"floating_base_{n}") for n in ("x", "z", "qw")}
    x = 0.04 * np.arange(FRAMES)
    q[:, base["x"]], q[:, base["z"]], q[:, base["qw"]] = x, 0.78, 1.0
    t = np.arange(FRAMES) / 30.0
    trimesh.creation.box((0.3, 0.3, 0.3)).export(tmp_path / "box.obj")
    yaw = 0.05 * np.arange(FRAMES)
    R = np.stack([[[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]] for a in yaw])
    box = rwsdk.ObjectTrack("box", t, make_pose(R, np.stack([x + 0.35, 0 * x, 0 * x + 0.9], 1)), mesh=tmp_path / "box.obj")
    metadata = {"base_columns": [f"floating_base_{c}" for c in ("x", "y", "z", "qw", "qx", "qy", "qz")]}
    return rwsdk.RobotTrajectory("g1", names, t, q, metadata=metadata, objects=(box,))


def _replay_mocap(traj, demo=None):
    sim = simulator()
    seen = []

    def on_frame(k):
        m, d = sim.last_scene.model, sim.last_scene.data
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "obj_box")
        mid = m.body_mocapid[body]
        seen.append((d.mocap_pos[mid].copy(), d.mocap_quat[mid].copy(), d.xpos[body].copy()))

    rep = sim.replay(rwsdk.get_embodiment("g1"), traj, demo, on_frame=on_frame)
    return rep, seen


def test_humanoid_replay_shows_the_trajectory_box_moving_with_the_robot(tmp_path):
    traj = standing_walk(tmp_path)
    rep, seen = _replay_mocap(traj)
    assert rep.mode == "kinematic" and rep.success, rep.reason
    box = traj.objects[0]
    for k, (pos, quat, xpos) in enumerate(seen):
        np.testing.assert_allclose(pos, box.poses[k, :3, 3], atol=1e-12)
        np.testing.assert_allclose(xpos, box.poses[k, :3, 3], atol=1e-9)  # the body drawn is where the mocap is
        np.testing.assert_allclose(abs(quat[0]), np.cos(0.025 * k), atol=1e-9)  # yaw 0.05 k about z
    assert np.ptp([p[0] for p, _, _ in seen]) == pytest.approx(0.04 * (FRAMES - 1))


def test_the_trajectory_box_wins_over_the_demo_box_and_takes_its_mesh(tmp_path):
    traj = standing_walk(tmp_path)
    box = traj.objects[0]
    far = dataclasses.replace(box, poses=box.poses @ make_pose(np.eye(3), [0.0, 2.0, 0.0]))
    demo = rwsdk.HOIDemo(traj.timestamps, objects=(far,), frame="canonical", T_canonical_world=np.eye(4))
    meshless = dataclasses.replace(traj, objects=(dataclasses.replace(box, mesh=None),))
    _, seen = _replay_mocap(meshless, demo)  # the trajectory's poses, the demo's mesh
    np.testing.assert_allclose(np.stack([p for p, _, _ in seen]), box.poses[:, :3, 3], atol=1e-12)
    _, seen = _replay_mocap(dataclasses.replace(traj, objects=()), demo)  # no trajectory objects: the demo's, as before
    np.testing.assert_allclose(np.stack([p for p, _, _ in seen]), far.poses[:, :3, 3], atol=1e-12)


def test_rwsdk_render_draws_the_saved_trajectory_box(tmp_path):
    import imageio.v2 as iio

    traj = standing_walk(tmp_path)
    (tmp_path / "run").mkdir()
    rwsdk.save(traj, tmp_path / "run" / "g1.npz")  # the box mesh is embedded: it lies outside run/
    rwsdk.save(dataclasses.replace(traj, objects=()), tmp_path / "run" / "bare.npz")
    shares = {}
    for name in ("g1", "bare"):
        out = tmp_path / f"{name}.mp4"
        proc = render_in_subprocess([str(tmp_path / "run" / f"{name}.npz"), "--out", str(out), "--width", "160",
                                     "--height", "128", "--no-progress"])  # fmt: skip
        assert "kinematic replay, success=True" in proc.stdout
        frames = np.stack(list(iio.get_reader(str(out)).iter_data())).astype(float)
        r, g, b = frames[..., 0], frames[..., 1], frames[..., 2]
        orange = (r > 80) & (r > g + 40) & (g > b + 5)  # the objects' colour, rgba (0.85, 0.35, 0.2), lit or shaded
        shares[name] = orange.mean(axis=(1, 2, 3) if orange.ndim == 4 else (1, 2))
    assert (shares["g1"] > 5e-4).all(), shares["g1"]  # the box is in view on every frame (measured 0.07-0.56 %)
    assert (shares["bare"] < 1e-4).all(), shares["bare"]  # nothing of its colour without it


def test_an_arm_kinematic_replay_shows_the_trajectory_objects():
    from mujoco_testlib import embodiment, trajectory

    traj = trajectory("panda")  # rwsdk.retarget gave it the demo's box on its frames
    box = traj.objects[0]
    sim, seen = simulator(), []

    def on_frame(k):
        sc = sim.last_scene
        seen.append(sc.data.xpos[mujoco.mj_name2id(sc.model, mujoco.mjtObj.mjOBJ_BODY, "obj_box")].copy())

    rep = sim.replay(embodiment("panda"), traj, on_frame=on_frame)  # no demo: kinematic
    assert rep.mode == "kinematic" and rep.success, rep.reason
    assert list(sim.last_scene.shown) == ["box"] and rep.max_penetration == 0.0  # shown, never in contact
    np.testing.assert_allclose(np.stack(seen), box.poses[:, :3, 3], atol=1e-9)
    bare = simulator()
    bare.replay(embodiment("panda"), dataclasses.replace(traj, objects=()))
    assert bare.last_scene.shown == {}
