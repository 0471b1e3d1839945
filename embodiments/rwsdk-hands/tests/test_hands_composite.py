"""The UR5e + Inspire composite: the arm follows the wrist, the hand the fingers, in one trajectory."""

from __future__ import annotations

import numpy as np
import pytest

import rwsdk
from rwsdk.canonical import canonicalize
from rwsdk.core.demo import HOIDemo
from rwsdk.core.hand import HandTrack

from hands_testlib import sample_demo, synthetic_local


@pytest.fixture(scope="module")
def composite():
    return rwsdk.get_plugin("embodiment", "ur5e-inspire-right")


def test_mount_is_the_robosuite_mounting_rotation(composite) -> None:
    # inspire_right_hand.xml: root body quat (0.7071068, 0.7071068, 0, 0) = +90 deg about x
    assert np.allclose(composite.mount, [[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], atol=1e-6)
    assert composite.joint_names[:6] == composite.arm.spec.joints and len(composite.joint_names) == 6 + 12


def test_arm_follows_a_moving_wrist_and_hand_follows_fingers(composite) -> None:
    arm, hand = composite.arm, composite.hand
    T = 30
    rng = np.random.default_rng(7)
    s = np.linspace(0, 1, T)[:, None]
    q_arm = arm.spec.home + 0.3 * np.sin(2 * np.pi * s) * rng.uniform(-1, 1, 6)
    tcp = arm.model.fk_batch(q_arm)
    wrist = tcp @ np.linalg.inv(arm.spec.tcp) @ composite.mount @ hand.side_spec.wrist  # human wrist pose, canonical frame
    lo, hi = hand.joint_limits()
    q_hand = lo + (hi - lo) * (0.5 + 0.4 * np.sin(2 * np.pi * s + rng.uniform(0, 6, len(lo))))
    local = synthetic_local(hand, q_hand)
    kp = np.einsum("tij,tkj->tki", wrist[:, :3, :3], local) + wrist[:, None, :3, 3]
    ts = np.arange(T) / 30.0
    demo = HOIDemo(timestamps=ts, hands=(HandTrack("right", ts, kp),), frame="canonical", T_canonical_world=np.eye(4))
    traj = composite.retarget(
        demo, objective="position", max_iter=100, restart_error=0.002, penetration=False, temporal_weight=0.0
    )
    assert traj.q.shape == (T, 18)
    assert np.nanmax(traj.pos_residual) < 1e-3 and np.nanmax(traj.rot_residual) < 1e-2
    assert np.allclose(traj.ee_poses[:, :3, 3], tcp[:, :3, 3], atol=1e-3)
    assert traj.metadata["hand_metrics"]["fingertip_err_max_m"] < 0.005
    lo_all, hi_all = composite.joint_limits()
    assert ((traj.q >= lo_all - 1e-9) & (traj.q <= hi_all + 1e-9)).all()


def test_real_recording_through_the_composite(composite) -> None:
    canon = canonicalize(sample_demo())[0]
    traj = composite.retarget(canon, objective="vector")
    assert traj.metadata["hand_metrics"]["fingertip_err_mean_m"] < 0.025
    assert traj.metadata["arm"]["max_pos_err_m"] < 1e-3
