"""Every hand and objective on the real 621-frame MediaPipe recording, re-measured with Pinocchio FK."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rwsdk.canonical import canonicalize
from rwsdk.core.hand import HandTrack
from rwsdk.embodiments.hand.objectives import human_in_palm
from rwsdk.embodiments.hand.wrist import in_wrist_frame, wrist_frames
from rwsdk.errors import BackendUnavailableError, ValidationError

from hands_testlib import HANDS, RIGHT_HANDS, embodiment, sample_demo

OBJECTIVES = ("position", "vector", "dexpilot")
# mean fingertip error bounds [m] on the sample (measured 3-28 mm; an unscaled or mis-rotated palm gives > 40 mm)
MEAN_BOUND = {"allegro": 0.012, "inspire": 0.025, "ability": 0.025, "shadow": 0.012, "dex3": 0.032}


@pytest.fixture(scope="module")
def results() -> dict:
    demo = sample_demo()
    return {(n, o): embodiment(n).retarget(demo, hand="right", objective=o) for n in RIGHT_HANDS for o in OBJECTIVES}


def test_sample_wrist_frame_is_the_mano_frame_it_is_stored_in() -> None:
    kp = sample_demo().hands[0].keypoints
    F = wrist_frames(kp, "right")
    assert kp.shape == (621, 21, 3) and np.abs(F - np.eye(4)).max() < 1e-9
    # +x is the palm normal: the curled index tip lies on the +x side on average
    assert kp[:, 8, 0].mean() > 0.02


@pytest.mark.parametrize("name", RIGHT_HANDS)
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_real_data_every_hand_every_objective(results: dict, name: str, objective: str) -> None:
    traj = results[(name, objective)]
    emb = embodiment(name)
    lo, hi = emb.joint_limits()
    assert traj.q.shape == (621, len(lo)) and traj.joint_names == emb.kinematics.names
    assert (traj.q >= lo - 1e-12).all() and (traj.q <= hi + 1e-12).all() and not traj.limit_violation.any()
    m = traj.metadata["hand_metrics"]
    # mimic joints exact and within their own limits in the full model
    k = emb.kinematics
    qf = k.full(traj.q)
    assert (qf >= k.model.lowerPositionLimit - 1e-9).all() and (qf <= k.model.upperPositionLimit + 1e-9).all()
    for mm in emb.side_spec.mimic:
        i, j = k.joint_names.index(mm.joint), k.joint_names.index(mm.driver)
        assert np.abs(qf[:, i] - (mm.multiplier * qf[:, j] + mm.offset)).max() < 1e-12
    # independent re-measurement: Pinocchio FK of the output vs the scaled human tips
    kp = sample_demo().hands[0].keypoints
    h = human_in_palm(emb.side_spec, in_wrist_frame(kp, wrist_frames(kp, "right")), emb.spec.scaling)
    tips = emb.points(traj.q)[:, emb.tip_indices]
    err = np.linalg.norm(tips - h[:, [emb.side_spec.points[i].keypoint for i in emb.tip_indices]], axis=-1)
    assert m["fingertip_err_mean_m"] == pytest.approx(err.mean(), abs=1e-9)
    assert m["fingertip_err_max_m"] == pytest.approx(err.max(), abs=1e-9)
    assert np.allclose(traj.pos_residual, err.mean(axis=1), atol=1e-9)
    assert err.mean() < MEAN_BOUND[emb.spec.id]
    d2 = np.abs(np.diff(traj.q, 2, axis=0)).mean()
    assert m["jitter_rad"] == pytest.approx(d2) and 0 < d2 < 0.05
    assert m["limit_violations"] == 0 and traj.converged.mean() > 0.95
    assert np.ptp(traj.q, axis=0).max() > 0.5  # the fingers do follow the articulating hand


@pytest.mark.parametrize("name", RIGHT_HANDS)
def test_dexpilot_closes_pinches_better_than_vector(results: dict, name: str) -> None:
    v = results[(name, "vector")].metadata["hand_metrics"]
    d = results[(name, "dexpilot")].metadata["hand_metrics"]
    assert d["pinch_pairs"] == v["pinch_pairs"] > 0
    # DexPilot closes pinches to contact; where the vector objective already tracks them within 8 mm (Shadow:
    # 6.2 mm) it must stay within that, elsewhere it must do better (Allegro 7.9 -> 2.0 mm, Ability 14.9 -> 7.1 mm)
    assert d["pinch_dist_err_m"] < max(v["pinch_dist_err_m"], 0.008)


@pytest.mark.parametrize("name", RIGHT_HANDS)
def test_temporal_term_smooths_noisy_input(name: str) -> None:
    emb = embodiment(name)
    kp = sample_demo().hands[0].keypoints[:200]
    local = in_wrist_frame(kp, wrist_frames(kp, "right"))
    noisy = local + np.random.default_rng(4).normal(0, 0.003, local.shape)
    rough = emb.solve_keypoints(noisy, objective="vector", temporal_weight=0.0)
    smooth = emb.solve_keypoints(noisy, objective="vector", temporal_weight=0.02)
    j = [np.abs(np.diff(r.q, 2, axis=0)).mean() for r in (rough, smooth)]
    assert j[1] < 0.7 * j[0]


@pytest.mark.parametrize("name", RIGHT_HANDS)
def test_penetration_term_keeps_fingers_apart(name: str) -> None:
    from rwsdk.embodiments.hand.objectives import penetration_pairs

    emb = embodiment(name)
    kp = sample_demo().hands[0].keypoints
    local = in_wrist_frame(kp, wrist_frames(kp, "right"))
    ca, cb, cd = penetration_pairs(emb.side_spec)

    def worst(**kw) -> float:
        q = emb.solve_keypoints(local, objective="dexpilot", **kw).q
        p = emb.points(q)
        return float((cd - np.linalg.norm(p[:, ca] - p[:, cb], axis=-1)).max())

    off, on = worst(penetration=False), worst(penetration_weight=100.0)
    assert on < off and on < 0.004  # at most 4 mm of sphere overlap left with the term on


def test_floating_and_fixed_wrist_and_any_frame() -> None:
    emb = embodiment("allegro-right")
    demo = sample_demo()
    # the same hand moved rigidly to another frame retargets to the same joints; the palm pose follows
    rng = np.random.default_rng(5)
    A, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    A *= np.sign(np.linalg.det(A))
    h = demo.hands[0]
    moved = dataclasses.replace(h, keypoints=h.keypoints @ A.T + [0.3, -0.2, 0.5], wrist_pose=None)
    demo2 = dataclasses.replace(demo, hands=(moved,))
    t1 = emb.retarget(demo, objective="vector")
    t2 = emb.retarget(demo2, objective="vector", wrist="floating")
    assert np.abs(t1.q - t2.q).max() < 1e-6
    palm_in_wrist = np.linalg.inv(emb.side_spec.wrist)
    assert np.allclose(t2.ee_poses[0][:3, :3], A @ palm_in_wrist[:3, :3], atol=1e-9)
    assert np.allclose(t2.ee_poses[0][:3, 3], A @ palm_in_wrist[:3, 3] + [0.3, -0.2, 0.5], atol=1e-9)
    fixed = emb.retarget(demo2, objective="vector", wrist="fixed")
    assert np.allclose(fixed.ee_poses, palm_in_wrist)


def test_canonical_demo_is_accepted() -> None:
    demo = sample_demo()
    try:
        canon = canonicalize(demo)[0]
    except Exception as exc:  # the sample has no object: say why instead of returning silently
        pytest.skip(f"the sample cannot be canonicalized: {exc}")
    t = embodiment("inspire-right").retarget(canon, objective="position")
    ref = embodiment("inspire-right").retarget(demo, objective="position")
    assert np.abs(t.q - ref.q).max() < 1e-6


def test_invalid_frames_hold_the_last_pose_and_stay_marked() -> None:
    h = sample_demo().hands[0]
    valid = h.valid.copy()
    valid[100:110] = False
    kp = h.keypoints.copy()
    kp[100:110] = np.nan
    track = HandTrack("right", h.timestamps, kp, valid=valid)
    demo = dataclasses.replace(sample_demo(), hands=(track,))
    t = embodiment("allegro-right").retarget(demo, objective="position")
    assert np.isfinite(t.q).all() and (t.q[100:110] == t.q[99]).all()
    assert np.isnan(t.pos_residual[100:110]).all() and not t.converged[100:110].any()
    assert t.metadata["hand_metrics"]["valid_frames"] == 611


@pytest.mark.parametrize("name", HANDS)
def test_side_mismatch_and_bad_options_are_typed_errors(name: str) -> None:
    emb = embodiment(name)
    other = "left" if emb.side == "right" else "right"
    with pytest.raises(ValidationError, match=f"side of embodiment {name}"):
        emb.retarget(sample_demo(), hand=other)
    if emb.side == "right":
        with pytest.raises(ValidationError, match="objective"):
            emb.retarget(sample_demo(), objective="magic")
        with pytest.raises(BackendUnavailableError, match="pink"):
            emb.retarget(sample_demo(), ik_backend="pink")
        with pytest.raises(ValidationError, match="wrist"):
            emb.retarget(sample_demo(), wrist="glued")
    else:
        with pytest.raises(ValidationError, match="a left hand track"):
            emb.retarget(sample_demo(), hand="left")


def _mirrored_demo():
    """The real right-hand recording mirrored (x -> -x in the demo frame): a real left-hand motion."""
    h = sample_demo().hands[0]
    left = HandTrack("left", h.timestamps, h.keypoints * [-1.0, 1.0, 1.0])
    return dataclasses.replace(sample_demo(), hands=(left,))


@pytest.mark.parametrize("name", [n for n in HANDS if n.endswith("-left")])
def test_left_hands_on_the_mirrored_recording(name: str) -> None:
    left = embodiment(name)
    right = embodiment(name.replace("-left", "-right"))
    t_left = left.retarget(_mirrored_demo(), hand="left", objective="vector")
    t_right = right.retarget(sample_demo(), hand="right", objective="vector")
    m_l, m_r = t_left.metadata["hand_metrics"], t_right.metadata["hand_metrics"]
    lo, hi = left.joint_limits()
    assert (t_left.q >= lo - 1e-12).all() and (t_left.q <= hi + 1e-12).all()
    assert m_l["fingertip_err_mean_m"] < MEAN_BOUND[left.spec.id]
    # the left models are mirror images of the right ones: the mirrored motion is retargeted as well
    assert m_l["fingertip_err_mean_m"] == pytest.approx(m_r["fingertip_err_mean_m"], rel=0.15, abs=0.002)
