"""The whole-body solver's Jacobians against finite differences, and its limit handling."""

from __future__ import annotations

import numpy as np
import pytest

from rwsdk.embodiments.humanoid.solver import FrameTargets, WholeBodyIK

from humanoid_helpers import embodiment


@pytest.mark.parametrize("rid", ["g1", "talos"])
def test_compiled_forward_kinematics_matches_pinocchio(rid: str) -> None:
    import pinocchio as pin

    from rwsdk.embodiments.humanoid.flat import from_state, to_state
    from rwsdk.embodiments.humanoid.kernels import forward

    hm = embodiment(rid).model
    ik = WholeBodyIK(hm, embodiment(rid).solver_weights())
    parents, placements, axes, _, fjoint, frot, ftrans = ik.flat.kin[:7]
    frames = [*hm.point_ids, *np.ravel(hm.corner_ids).tolist(), *hm.foot_ids, hm.base_id, hm.torso_id]
    for seed in range(3):
        np.random.seed(seed)
        q = pin.randomConfiguration(hm.model, np.r_[-np.ones(7), hm.lower], np.r_[np.ones(7), hm.upper])
        p, R, qj = to_state(q)
        _, _, _, Rf, pf = forward(p, R, qj, parents, placements, axes, fjoint, frot, ftrans)
        pin.framesForwardKinematics(hm.model, hm.data, q)
        for i, f in enumerate(frames):
            np.testing.assert_allclose(pf[i], hm.data.oMf[f].translation, atol=1e-12)
            np.testing.assert_allclose(Rf[i], hm.data.oMf[f].rotation, atol=1e-12)
        back = from_state(p, R, qj)  # the same configuration (quaternion sign may differ)
        assert np.abs(pin.difference(hm.model, q, back)).max() < 1e-12


@pytest.mark.parametrize("rid", ["g1", "talos"])
def test_stacked_jacobian_matches_finite_differences(rid: str) -> None:
    import pinocchio as pin

    from rwsdk.embodiments.humanoid.flat import to_state
    from rwsdk.embodiments.humanoid.kernels import stack
    from rwsdk.kinematics.rotation_kernels import exp3

    emb = embodiment(rid)
    hm = emb.model
    rng = np.random.default_rng(11)
    np.random.seed(11)
    q = pin.randomConfiguration(hm.model, np.r_[-np.ones(7), hm.lower], np.r_[np.ones(7), hm.upper])
    K = len(hm.point_ids)
    foot = np.eye(4)
    foot[:3, :3], foot[:3, 3] = pin.exp3(np.array([0.0, 0.0, 0.4])), [0.1, 0.2, 0.03]
    t = FrameTargets(
        rng.normal(size=(K, 3)),
        rng.uniform(0.5, 2.0, K),
        pin.exp3(rng.normal(size=3)),
        pin.exp3(rng.normal(size=3)),
        (foot, None),
    )
    ik = WholeBodyIK(hm, emb.solver_weights())
    e0, J, cz0, cJ = ik.stack(q, t)
    p, R, qj = to_state(q)
    h = 1e-7
    for i in range(hm.model.nv):  # the kernels' tangent: p += dp, R = exp(dtheta) R, q += dq
        dv = np.zeros(hm.model.nv)
        dv[i] = h
        e1, _, cz1, _ = stack(p + dv[:3], exp3(dv[3:6]) @ R, qj + dv[6:], *ik._args(t), ik._W)
        np.testing.assert_allclose((e1 - e0) / h, J[:, i], atol=2e-4 * max(1.0, np.abs(J[:, i]).max()))
        np.testing.assert_allclose((cz1 - cz0) / h, cJ[:, i], atol=1e-4)


def test_solution_stays_within_position_and_velocity_limits() -> None:
    emb = embodiment("g1")
    hm = emb.model
    K = len(hm.point_ids)
    far = np.tile([0.0, 0.0, 3.0], (K, 1))  # unreachable: every joint is pushed to a bound
    t = FrameTargets(far, np.ones(K), None, None, (None, None))
    ik = WholeBodyIK(hm, emb.solver_weights())
    dt = 1 / 120
    q, _ = ik.solve(t, hm.q_home, dt, max_iters=30)
    step = np.abs(q[7:] - hm.q_home[7:])
    assert (step <= hm.velocity * dt + 1e-12).all()
    assert step.max() > 0.5 * (hm.velocity * dt).min()  # it did move
    unlimited, _ = WholeBodyIK(hm, emb.solver_weights(velocity_limits=False)).solve(t, hm.q_home, dt, max_iters=30)
    assert (np.abs(unlimited[7:] - hm.q_home[7:]) > hm.velocity * dt + 1e-6).any()  # the option turns the window off
    # targets made by FK of a posture with the left elbow 0.4 rad past its upper limit
    from rwsdk.embodiments.humanoid.model import frame_positions

    j = hm.joints.index("left_elbow_joint")
    q_out = hm.q_home.copy()
    q_out[7 + j] = hm.upper[j] + 0.4
    t2 = FrameTargets(frame_positions(hm, q_out, hm.point_ids), np.ones(K), None, None, (None, None))
    q2, _ = ik.solve(t2, hm.q_home, None, max_iters=40)
    assert (q2[7:] >= hm.lower - 1e-12).all() and (q2[7:] <= hm.upper + 1e-12).all()
    assert q2[7 + j] > hm.q_home[7 + j] + 0.5  # bent towards the target, stopped inside its range
    assert ik.cost(q2, t2, hm.q_home) < 0.1 * ik.cost(hm.q_home, t2, hm.q_home)


def test_bad_solver_options_are_typed_errors() -> None:
    from rwsdk.errors import ValidationError

    emb = embodiment("g1")
    with pytest.raises(ValidationError, match="velocity_limits"):
        emb.solver_weights(velocity_limits="no")
    with pytest.raises(ValidationError, match="keys among"):
        emb.solver_weights(dampng=1.0)


def test_deterministic_single_frame() -> None:
    emb = embodiment("g1")
    hm = emb.model
    rng = np.random.default_rng(5)
    t = FrameTargets(rng.normal(size=(len(hm.point_ids), 3)) * 0.3, np.ones(len(hm.point_ids)), None, None, (None, None))
    a, _ = WholeBodyIK(hm, emb.solver_weights()).solve(t, hm.q_home, None)
    b, _ = WholeBodyIK(hm, emb.solver_weights()).solve(t, hm.q_home, None)
    np.testing.assert_array_equal(a, b)


def test_position_only_sphere_frames_match_the_full_forward_kinematics() -> None:
    from rwsdk.embodiments.humanoid.flat import flatten, to_state
    from rwsdk.embodiments.humanoid.kernels import forward

    emb = embodiment("g1")
    flat = flatten(emb.model, emb.self_spheres)
    parents, placements, axes, _, fjoint, frot, ftrans = flat.kin[:7]
    core = flat.K + 2 * flat.C + 4
    assert len(fjoint) > core + 100  # the sphere centres are most of the frames
    q = emb.model.q_home.copy()
    q[7:] += np.random.default_rng(3).normal(scale=0.2, size=len(q) - 7)
    full = forward(*to_state(q), parents, placements, axes, fjoint, frot, ftrans)
    lean = forward(*to_state(q), parents, placements, axes, fjoint, frot, ftrans, core)
    np.testing.assert_array_equal(lean[4], full[4])  # every position, bit for bit
    np.testing.assert_array_equal(lean[3][:core], full[3][:core])  # the rotations of the task frames
