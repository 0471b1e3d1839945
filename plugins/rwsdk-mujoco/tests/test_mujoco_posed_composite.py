"""An arm + hand composite replays kinematically: the arm's model file with the hand's attached on its flange
(PosedModel.attached), MuJoCo's kinematics of both files agreeing with the embodiment's Pinocchio FK."""

from __future__ import annotations

import dataclasses
import functools

import mujoco
import numpy as np
import pytest
from mujoco_testlib import simulator

import rwsdk

COMPOSITE = "ur5e-inspire-right"


@functools.cache
def _composite() -> tuple:
    if COMPOSITE not in {r.name for r in rwsdk.list_plugins("embodiment")}:
        pytest.skip(f"{COMPOSITE} (rwsdk-hands) is not installed")
    demo = rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=0))[0]
    emb = rwsdk.get_embodiment(COMPOSITE)
    return emb, rwsdk.retarget(demo, emb), demo


def test_a_composite_replays_arm_and_hand_kinematically() -> None:
    emb, traj, demo = _composite()
    sim = simulator()
    rep = sim.replay(emb, traj, demo)
    assert rep.mode == "kinematic" and rep.success, rep.reason
    assert rep.frames == traj.num_frames and rep.ee_error_max < 1e-9  # the arm's links and the hand's fingertips
    m, d = sim.last_scene.model, sim.last_scene.data
    palm = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"attached1_{emb.hand.side_spec.palm_frame}")
    assert palm >= 0  # the hand's file is in the scene, beside the arm's
    flange = traj.ee_poses[-1] @ np.linalg.inv(emb.arm.spec.tcp) @ emb.mount
    np.testing.assert_allclose(d.xpos[palm], flange[:3, 3], atol=1e-9)  # the palm sits on the arm's flange


def test_a_hand_off_the_flange_fails_the_replay() -> None:
    emb, traj, demo = _composite()

    class HandOffByTwoCentimetres:  # the hand's FK disagrees with where its file is posed from frame 5 on
        name = COMPOSITE
        capabilities = frozenset({"posed_model"})

        def posed_model(self, trajectory):
            pm = emb.posed_model(trajectory)
            hand = pm.attached[0]
            roots = hand.root_poses.copy()
            roots[5:, 2, 3] += 0.02
            return dataclasses.replace(pm, attached=(dataclasses.replace(hand, root_poses=roots),))

    rep = simulator().replay(HandOffByTwoCentimetres(), traj, demo)
    assert not rep.success and rep.failure_frame == 5
    assert rep.ee_error_max == pytest.approx(0.02, abs=1e-9)
