"""Physics / weld / kinematic replay: success, failure detection, determinism, state save/restore."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
from mujoco_testlib import demo, embodiment, simulator, trajectory

import rwsdk
from rwsdk.errors import FrameMismatchError, ValidationError


def _hold(seed: int = 0) -> tuple[int, int]:
    s = next(s for s in demo(seed).segments if s.label == "hold")
    return s.start, s.end


def test_panda_physics_grasp_lifts_and_places_the_box() -> None:
    sim = simulator()
    rep = sim.replay(embodiment("panda"), trajectory("panda"), demo(0))
    start, end = _hold()
    assert rep.mode == "physics"
    assert rep.success, rep.reason
    assert rep.failure_frame is None and not rep.dropped
    assert start <= rep.grasp_frames[0] < end
    assert rep.contact_events >= 2  # both fingers touched the box
    assert rep.object_pos_error < 0.03 and rep.object_tilt_error < 0.2
    assert rep.ee_error_max < 0.01  # servos follow the trajectory's FK within 1 cm
    assert rep.max_penetration < 0.01


def test_gripper_left_open_is_a_failure_with_the_frame_and_reason() -> None:
    traj = trajectory("panda")
    q = traj.q.copy()
    q[:, 7:] = embodiment("panda").spec.gripper.open  # never close the fingers
    opened = dataclasses.replace(traj, q=q, gripper=np.zeros(traj.num_frames))
    rep = simulator().replay(embodiment("panda"), opened, demo(0))
    assert not rep.success
    assert rep.failure_frame == traj.num_frames - 1
    assert "no grasp" in rep.reason
    assert rep.object_pos_error > 0.05  # the box stayed where it was; the demo moved it


def test_closing_but_slipping_box_is_reported_as_dropped() -> None:
    traj = trajectory("panda")
    start, end = _hold()
    q = traj.q.copy()
    mid = (start + end) // 2
    q[mid:end, 7:] = embodiment("panda").spec.gripper.open  # open the fingers in the middle of the hold
    rep = simulator().replay(embodiment("panda"), dataclasses.replace(traj, q=q), demo(0))
    assert rep.dropped and not rep.success
    assert mid <= rep.failure_frame < end
    assert "dropped" in rep.reason


def test_a_trajectory_whose_ik_reached_no_frame_is_not_a_success() -> None:
    """The HOT3D excerpt on so100: IK 0 %, nothing lifted, the object left where the human left it, so every object
    check passed; the same physics with the converged flags all False is a failure naming the IK, with one True not."""
    traj = trajectory("panda")
    none = np.zeros(traj.num_frames, bool)
    rep = simulator().replay(embodiment("panda"), dataclasses.replace(traj, converged=none), demo(0))
    assert not rep.success and rep.failure_frame == 0
    assert "IK converged on none" in rep.reason
    assert rep.object_pos_error < 0.03  # the object checks alone would have passed
    one = none.copy()
    one[0] = True
    assert simulator().replay(embodiment("panda"), dataclasses.replace(traj, converged=one), demo(0)).success


def test_sawyer_gets_the_rethink_gripper_composed_and_grasps_physically() -> None:
    sim = simulator()
    rep = sim.replay(embodiment("sawyer"), trajectory("sawyer"), demo(0))
    assert rep.mode == "physics" and rep.gripper_model.endswith("rethink_gripper.xml")
    assert rep.success, rep.reason
    assert rep.contact_events >= 2
    sc = sim.last_scene
    fingers = [sc.qpos_of_column[c] for c in sorted(sc.qpos_of_column)[-2:]]
    gap = sc.data.qpos[fingers]
    assert np.all(np.abs(gap) < 0.0209)  # the joints stayed within the file's slide ranges
    bare = sim.replay(embodiment("sawyer"), trajectory("sawyer"), demo(0), compose_gripper=False)
    assert bare.mode == "weld" and bare.gripper_model == "none"


def test_physics_replay_is_deterministic_and_state_restores() -> None:
    sim = simulator()
    a = sim.replay(embodiment("panda"), trajectory("panda"), demo(0)).to_dict()
    s0 = sim.get_state()
    b = sim.replay(embodiment("panda"), trajectory("panda"), demo(0)).to_dict()
    assert a == b
    np.testing.assert_array_equal(sim.get_state(), s0)  # same final state bit for bit
    sc = sim._scene
    mujoco.mj_step(sc.model, sc.data)
    after = sim.get_state()
    sim.set_state(s0)
    np.testing.assert_array_equal(sim.get_state(), s0)
    mujoco.mj_step(sc.model, sc.data)
    np.testing.assert_array_equal(sim.get_state(), after)  # stepping from the restored state repeats exactly


def test_kinematic_mode_tracks_the_embodiment_fk_exactly() -> None:
    rep = simulator().replay(embodiment("xarm7"), trajectory("xarm7"))
    assert rep.mode == "kinematic" and rep.success
    assert rep.ee_error_max < 1e-9
    assert rep.object_pos_error is None


def test_bad_inputs_raise_typed_errors() -> None:
    sim = simulator()
    world = rwsdk.generate_pick_and_place(seed=0)
    with pytest.raises(FrameMismatchError):
        sim.replay(embodiment("panda"), trajectory("panda"), world)
    with pytest.raises(ValidationError, match="mode"):
        sim.replay(embodiment("panda"), trajectory("panda"), demo(0), mode="fast")
    with pytest.raises(ValidationError, match="demo"):
        sim.replay(embodiment("panda"), trajectory("panda"), None, mode="weld")
    with pytest.raises(ValidationError, match="tolerances"):
        sim.replay(embodiment("panda"), trajectory("panda"), demo(0), pos_tolerance=0.01)
    with pytest.raises(ValidationError, match="ur5e joints"):
        sim.replay(embodiment("ur5e"), trajectory("panda"), demo(0))
