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


def test_mount_puts_the_palm_on_the_flange_face_with_the_fingers_out(composite) -> None:
    # spec [mount_offset] rpy (pi, 0, 0) on the hand file's root quat (+90 deg about x): Rx(-90), palm origin on the flange
    assert np.allclose(composite.mount, [[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]], atol=1e-6)
    assert composite.joint_names[:6] == composite.arm.spec.joints and len(composite.joint_names) == 6 + 12


def _in_flange(composite, points_palm: np.ndarray) -> np.ndarray:
    return points_palm @ composite.mount[:3, :3].T + composite.mount[:3, 3]


def test_fingertips_point_away_from_the_arm(composite) -> None:
    """FK: at rest and closed, every fingertip lies farther out along the flange normal (+z, the arm's tool
    direction) than the palm origin, which lies farther out than wrist_3_link's origin."""
    import mujoco

    from rwsdk.embodiments.model_source import resolve

    arm, hand = composite.arm, composite.hand
    m = mujoco.MjModel.from_xml_path(str(resolve(arm.spec.model)[0]))
    flange = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, arm.spec.ee_frame)
    assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.body_parentid[flange])) == "wrist_3_link"
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, m.body_quat[flange])
    wrist3 = -R.reshape(3, 3).T @ m.body_pos[flange]  # wrist_3_link's origin in the flange frame
    assert wrist3[2] < -0.05  # the flange face is 98 mm out from wrist_3's axis point
    lo, hi = hand.joint_limits()
    for q in (hand.rest_pose(), hi, lo):
        tips = _in_flange(composite, hand.points(q[None])[0, hand.tip_indices])
        assert (tips[:, 2] > composite.mount[2, 3] + 0.05).all(), tips
    assert composite.mount[2, 3] > wrist3[2]
    assert np.allclose(composite.mount @ np.linalg.inv(composite.spec.mount_offset), _file_palm(composite), atol=1e-6)


def _file_palm(composite) -> np.ndarray:
    import dataclasses

    from rwsdk.embodiments.composite.embodiment import ArmHandEmbodiment

    return ArmHandEmbodiment(dataclasses.replace(composite.spec, mount_offset=np.eye(4)), "right").mount


@pytest.mark.parametrize(
    "table, message",
    [
        ("mount_offset = 3", "[mount_offset] is not a table"),
        ("[mount_offset]\nxyz = [0.0, 0.0]\nrpy = [0.0, 0.0, 0.0]", "xyz must be an array of 3"),
        ("[mount_offset]\nxyz = [0.0, 0.0, 0.0]", "rpy is missing"),
        ("[mount_offset]\nmatrix = [[1, 0], [0, 1]]", "4x4"),
    ],
)
def test_a_malformed_mount_offset_is_a_file_format_error(composite, tmp_path, table, message) -> None:
    import shutil

    from rwsdk.embodiments.spec import load_spec
    from rwsdk.errors import FileFormatError

    d = tmp_path / "ur5e_inspire"
    shutil.copytree(composite.spec.directory, d)
    text = (d / "spec.toml").read_text()
    top = text[: text.index("\n[mount_offset]") + 1]
    (d / "spec.toml").write_text(top + table + "\n")
    with pytest.raises(FileFormatError, match=message.replace("[", r"\[").replace("]", r"\]")):
        load_spec(d, "arm+hand")
    (d / "spec.toml").write_text(top)  # no [mount_offset]: the hand file's world frame sits on the flange
    assert np.allclose(load_spec(d, "arm+hand").mount_offset, np.eye(4))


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


def test_the_base_moves_back_when_the_flange_targets_stand_near_it(composite) -> None:
    """placed_arm: flange targets nearer the base than the spec's base-to-object distance (UR5e: 0.45 m) move the
    base back along its horizontal line to the object by the difference of the median; farther ones leave the arm."""
    from rwsdk.conventions import make_pose

    base = np.asarray(composite.arm.spec.base.pose, float)
    r0 = np.linalg.norm(base[:2, 3])
    u = -base[:2, 3] / r0  # from the base towards the object
    near = np.stack([make_pose(np.eye(3), np.r_[base[:2, 3] + d * u, 0.2]) for d in (0.20, 0.25, 0.30)])
    arm, shift = composite.placed_arm(near)
    assert shift == pytest.approx(r0 - 0.25)
    moved = np.asarray(arm.model.base_pose)
    assert np.linalg.norm(moved[:2, 3]) == pytest.approx(r0 + shift)
    np.testing.assert_allclose(moved[:3, :3], base[:3, :3])
    assert moved[2, 3] == pytest.approx(base[2, 3])
    assert np.linalg.norm(near[1, :2, 3] - moved[:2, 3]) == pytest.approx(r0)  # the median target at the spec's distance
    np.testing.assert_allclose(composite.arm.model.base_pose, base)  # the composite's own arm is left as it was
    far = near.copy()
    far[:, :2, 3] = base[:2, 3] + 0.6 * u
    assert composite.placed_arm(far) == (composite.arm, 0.0)


def test_a_recording_whose_flange_stands_far_enough_keeps_the_spec_base(composite) -> None:
    """The bundled recording's flange targets stand at least the spec's distance from the base: no shift, the
    spec's base pose recorded (the TACO take, where they stand 0.23-0.34 m away, is moved back: the MuJoCo test)."""
    canon = canonicalize(sample_demo())[0]
    traj = composite.retarget(canon, objective="vector")
    assert traj.metadata["arm"]["base_shift_m"] == 0.0
    np.testing.assert_allclose(traj.metadata["base_pose"], composite.arm.spec.base.pose, atol=1e-12)
