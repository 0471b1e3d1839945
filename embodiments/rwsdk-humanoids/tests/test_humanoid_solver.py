"""The whole-body solver's Jacobians against finite differences, and its limit handling."""

from __future__ import annotations

import numpy as np
import pytest

from rwsdk_humanoids.solver import FrameTargets, WholeBodyIK

from humanoid_helpers import embodiment


@pytest.mark.parametrize("rid", ["g1", "talos"])
def test_stacked_jacobian_matches_finite_differences(rid: str) -> None:
    import pinocchio as pin

    emb = embodiment(rid)
    hm = emb.model
    rng = np.random.default_rng(11)
    q = pin.randomConfiguration(hm.model, np.r_[-np.ones(7), hm.lower], np.r_[np.ones(7), hm.upper])
    K = len(hm.point_ids)
    Rz = pin.exp3(np.array([0.0, 0.0, 0.4]))
    foot = np.eye(4)
    foot[:3, :3], foot[:3, 3] = Rz, [0.1, 0.2, 0.03]
    t = FrameTargets(
        rng.normal(size=(K, 3)),
        rng.uniform(0.5, 2.0, K),
        pin.exp3(rng.normal(size=3)),
        pin.exp3(rng.normal(size=3)),
        (foot, None),
    )
    ik = WholeBodyIK(hm, emb.solver_weights())
    q_ref = q.copy()  # the smoothness rows use d difference(q_ref, q) / dq = I, exact at q = q_ref
    e0, J, cz0, cJ = ik._stack(q, t, q_ref)
    h = 1e-7
    for i in rng.choice(hm.model.nv, 8, replace=False):
        dv = np.zeros(hm.model.nv)
        dv[i] = h
        e1, _, cz1, _ = ik._stack(pin.integrate(hm.model, q, dv), t, q_ref)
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
    # targets made by FK of a posture with the left elbow 0.4 rad past its upper limit
    from rwsdk_humanoids.model import frame_positions

    j = hm.joints.index("left_elbow_joint")
    q_out = hm.q_home.copy()
    q_out[7 + j] = hm.upper[j] + 0.4
    t2 = FrameTargets(frame_positions(hm, q_out, hm.point_ids), np.ones(K), None, None, (None, None))
    q2, _ = ik.solve(t2, hm.q_home, None, max_iters=40)
    assert (q2[7:] >= hm.lower - 1e-12).all() and (q2[7:] <= hm.upper + 1e-12).all()
    assert q2[7 + j] > hm.q_home[7 + j] + 0.5  # bent towards the target, stopped inside its range
    assert ik.cost(q2, t2, hm.q_home) < 0.1 * ik.cost(hm.q_home, t2, hm.q_home)


def test_deterministic_single_frame() -> None:
    emb = embodiment("g1")
    hm = emb.model
    rng = np.random.default_rng(5)
    t = FrameTargets(rng.normal(size=(len(hm.point_ids), 3)) * 0.3, np.ones(len(hm.point_ids)), None, None, (None, None))
    a, _ = WholeBodyIK(hm, emb.solver_weights()).solve(t, hm.q_home, None)
    b, _ = WholeBodyIK(hm, emb.solver_weights()).solve(t, hm.q_home, None)
    np.testing.assert_array_equal(a, b)
