"""Sequence IK on real arms (Panda, UR5 from example-robot-data): FK -> IK round trips, limits, velocity
limits, unreachable frames, self-collision flags, determinism, every installed backend agreeing, and
results that check themselves against Pinocchio FK."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pytest.importorskip("pinocchio", reason="the robotics extra (pin) is not installed")
pytest.importorskip("numba", reason="numba (robotics extra) is not installed")

from rwsdk.errors import (
    BackendUnavailableError,
    IKCheckError,
    MissingDependencyError,
    NonFiniteError,
    ShapeError,
    ValidationError,
)
from rwsdk.ik import IKOptions, available_backends, solve_pose, solve_sequence
from rwsdk.kinematics import RobotModel, example_robot, example_robot_data_dir

try:
    example_robot_data_dir()
except MissingDependencyError as exc:
    pytest.skip(f"example-robot-data is not installed: {exc}", allow_module_level=True)

ARMS = {"panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp"), "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0")}
NO_COLL = IKOptions(avoid_self_collision=False)


@pytest.fixture(scope="module")
def models() -> dict[str, RobotModel]:
    return {k: RobotModel.from_file(example_robot(rel), ee_frame=ee) for k, (rel, ee) in ARMS.items()}


def smooth_joint_path(model: RobotModel, rng: np.random.Generator, frames: int, waypoints: int = 5) -> np.ndarray:
    """(frames, n) joint path through random waypoints in the inner 80% of the limits (cosine blends)."""
    mid, half = 0.5 * (model.lower + model.upper), 0.4 * (model.upper - model.lower)
    W = mid + half * rng.uniform(-1, 1, size=(waypoints, model.nq))
    s = np.linspace(0, waypoints - 1, frames)
    i = np.minimum(s.astype(int), waypoints - 2)
    a = 0.5 - 0.5 * np.cos(np.pi * (s - i))
    return W[i] + a[:, None] * (W[i + 1] - W[i])


@pytest.mark.parametrize("arm", sorted(ARMS))
@pytest.mark.parametrize("frames", [200, 25], ids=["smooth", "fast"])
def test_round_trip_reaches_every_frame(models: dict[str, RobotModel], arm: str, frames: int) -> None:
    model = models[arm]
    Q = smooth_joint_path(model, np.random.default_rng(10 + frames), frames)
    targets = model.fk_batch(Q)
    res = solve_sequence(model, targets, options=NO_COLL).check()
    assert res.converged.all()
    assert res.pos_err.max() < 1e-4 and res.rot_err.max() < 1e-3
    assert model.within_limits(res.q).all()
    np.testing.assert_allclose(model.fk_batch(res.q)[:, :3, 3], targets[:, :3, 3], atol=1e-4)


@pytest.mark.parametrize("arm", sorted(ARMS))
def test_random_single_poses_converge_from_neutral(models: dict[str, RobotModel], arm: str) -> None:
    model = models[arm]
    rng = np.random.default_rng(21)
    for q in rng.uniform(model.lower, model.upper, size=(30, model.nq)):
        q_sol, pos, rot, ok = solve_pose(model, model.fk(q), options=NO_COLL)
        assert ok and pos < 1e-4 and rot < 1e-3
        assert model.within_limits(q_sol)


def test_unreachable_frames_are_flagged_and_stay_in_limits(models: dict[str, RobotModel]) -> None:
    model = models["panda"]
    Q = smooth_joint_path(model, np.random.default_rng(3), 60)
    targets = model.fk_batch(Q)
    targets[20:30, :3, 3] += [2.0, 0.0, 0.0]  # 2 m further than the arm reaches
    res = solve_sequence(model, targets, options=NO_COLL).check()
    assert not res.converged[20:30].any()
    assert (res.pos_err[20:30] > 0.5).all()  # the Panda reaches about 0.85 m from its shoulder
    assert res.converged[:20].all() and res.converged[30:].all()  # frame 30 recovers through restarts
    # restarts ran on frame 20 and then were skipped inside the stretch (restart_interval), bounding the cost
    assert res.iterations[20] > 10 * NO_COLL.max_iters and (res.iterations[21:30] <= NO_COLL.max_iters).all()
    assert model.within_limits(res.q).all() and res.limit_margin.min() >= 0.0
    assert res.summary()["converged_frames"] == int(res.converged.sum()) < 60


def test_velocity_limits_hold_and_infeasible_speed_is_flagged(models: dict[str, RobotModel]) -> None:
    model = models["ur5"]
    Q = smooth_joint_path(model, np.random.default_rng(8), 120, waypoints=3)
    targets = model.fk_batch(Q)
    needed = np.abs(np.diff(Q, axis=0)).max(axis=0)  # per-frame joint change of the reference path
    dt_ok = 1.25 * float((needed / model.velocity_limit).max())  # the reference path uses 80% of the limit
    res = solve_sequence(model, targets, q_init=Q[0], options=IKOptions(dt=dt_ok, avoid_self_collision=False)).check()
    step = np.abs(np.diff(res.q, axis=0))
    assert (step <= model.velocity_limit * dt_ok + 1e-12).all()
    assert res.converged.all()
    fast = solve_sequence(model, targets, q_init=Q[0], options=IKOptions(dt=dt_ok / 10, avoid_self_collision=False)).check()
    assert (np.abs(np.diff(fast.q, axis=0)) <= model.velocity_limit * dt_ok / 10 + 1e-12).all()
    assert not fast.converged.all()
    assert fast.pos_err[~fast.converged].min() >= 1e-4


def test_self_collision_is_flagged_truthfully_and_avoided_when_possible(models: dict[str, RobotModel]) -> None:
    model = models["ur5"]
    rng = np.random.default_rng(0)
    hits = np.array([q for q in rng.uniform(model.lower, model.upper, size=(200, 6)) if model.self_collision(q)][:8])
    assert len(hits) == 8
    targets = model.fk_batch(hits)
    plain = solve_sequence(model, targets, q_init=hits[0], options=NO_COLL)
    assert not plain.collision_checked and not plain.self_collision.any()
    res = solve_sequence(model, targets, q_init=hits[0]).check()
    assert res.collision_checked and res.converged.all()
    truth = np.array([model.self_collision(q) for q in res.q])
    np.testing.assert_array_equal(res.self_collision, truth)
    assert truth.sum() < sum(model.self_collision(q) for q in plain.q)


@pytest.mark.parametrize("backend", ["builtin", "pink"])
def test_two_runs_are_identical(models: dict[str, RobotModel], backend: str) -> None:
    if not available_backends()[backend].installed:
        pytest.skip(f"{backend} is not installed")
    model = models["panda"]
    targets = model.fk_batch(smooth_joint_path(model, np.random.default_rng(5), 30))
    a = solve_sequence(model, targets, backend=backend)
    b = solve_sequence(model, targets, backend=backend)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.iterations, b.iterations)


INSTALLED = [name for name, info in available_backends().items() if info.installed]


@pytest.mark.parametrize("backend", INSTALLED)
def test_every_installed_backend_reaches_the_same_tcp_poses(models: dict[str, RobotModel], backend: str) -> None:
    model = models["panda"]
    Q = smooth_joint_path(model, np.random.default_rng(12), 40)
    targets = model.fk_batch(Q)
    res = solve_sequence(model, targets, backend=backend, q_init=Q[0], options=NO_COLL).check()
    assert res.backend == backend and res.converged.all()
    achieved = model.fk_batch(res.q)
    np.testing.assert_allclose(achieved[:, :3, 3], targets[:, :3, 3], atol=1e-4)
    np.testing.assert_allclose(achieved[:, :3, :3], targets[:, :3, :3], atol=2e-3)


def test_mjcf_model_runs_on_builtin_and_placo(models: dict[str, RobotModel], tmp_path) -> None:
    mujoco = pytest.importorskip("mujoco")
    from rwsdk.ik.mujoco_model import urdf_for_mujoco

    xml = tmp_path / "panda.xml"
    mujoco.mj_saveLastXML(str(xml), mujoco.MjModel.from_xml_string(urdf_for_mujoco(models["panda"].urdf_xml)))
    mjcf = RobotModel.from_file(xml, ee_frame="panda_hand_tcp", joints=models["panda"].joint_names)
    targets = mjcf.fk_batch(smooth_joint_path(mjcf, np.random.default_rng(1), 10))
    for backend in [b for b in ("builtin", "placo") if b in INSTALLED]:
        assert solve_sequence(mjcf, targets, backend=backend).check().converged.all()


def test_backend_that_cannot_handle_the_model_says_why(models: dict[str, RobotModel]) -> None:
    if "mink" not in INSTALLED:
        pytest.skip("mink is not installed")
    # panda_joint8 is a fixed joint: a Pinocchio frame, but MuJoCo's URDF import has no body of that name
    model = RobotModel.from_file(example_robot(ARMS["panda"][0]), ee_frame="panda_joint8")
    target = model.fk(model.neutral())[None]
    with pytest.raises(BackendUnavailableError, match="no body or site named 'panda_joint8'"):
        solve_sequence(model, target, backend="mink")
    assert solve_sequence(model, target, backend="builtin").converged.all()


def test_check_catches_wrong_residuals_and_flags(models: dict[str, RobotModel]) -> None:
    model = models["ur5"]
    res = solve_sequence(model, model.fk_batch(smooth_joint_path(model, np.random.default_rng(2), 10)), options=NO_COLL)
    res.check()
    with pytest.raises(IKCheckError, match="pos_err"):
        dataclasses.replace(res, pos_err=res.pos_err + 1e-3).check()
    with pytest.raises(IKCheckError, match="converged flag"):
        dataclasses.replace(res, converged=~res.converged).check()
    q = res.q.copy()
    q[3, 0] = model.upper[0] + 0.1
    with pytest.raises(IKCheckError):
        dataclasses.replace(res, q=q).check()


def test_bad_inputs_raise_typed_errors(models: dict[str, RobotModel]) -> None:
    model = models["ur5"]
    good = model.fk(model.neutral())
    with pytest.raises(ShapeError, match="targets"):
        solve_sequence(model, good)
    bad = good[None].copy()
    bad[0, 0, 3] = np.nan
    with pytest.raises(NonFiniteError):
        solve_sequence(model, bad)
    with pytest.raises(ShapeError, match="q_init"):
        solve_sequence(model, good[None], q_init=np.zeros(7))
    with pytest.raises(BackendUnavailableError, match="unknown backend"):
        solve_sequence(model, good[None], backend="nope")
    with pytest.raises(ValidationError, match="pos_tol"):
        IKOptions(pos_tol=0.0)
    with pytest.raises(ValidationError, match="posture"):
        solve_sequence(model, good[None], options=IKOptions(posture=(0.0, 1.0)))
    assert set(available_backends()) == {"builtin", "pink", "mink", "placo"}
    assert available_backends()["placo"].formats == ("urdf", "mjcf")


@pytest.mark.parametrize("method", ["box_qp", "primal_active_set"])
def test_box_qp_matches_a_reference_qp_solver(method: str) -> None:
    """box_qp (primal-dual active set, primal fallback) and its fallback alone against daqp."""
    qpsolvers = pytest.importorskip("qpsolvers")
    from rwsdk.ik import box_qp as module
    from rwsdk.ik.lm_core import step_workspace

    box_qp = getattr(module, method)

    rng = np.random.default_rng(17)
    active = 0
    for _ in range(200):
        n = int(rng.integers(2, 40))  # up to a humanoid's 6 + 29 coordinates
        M = rng.normal(size=(n, n))
        H = M @ M.T + 1e-3 * np.eye(n)
        g = rng.normal(size=n) * 3
        q = rng.uniform(-1, 1, size=n)
        lo, hi = q - rng.uniform(0, 0.5, size=n), q + rng.uniform(0, 0.5, size=n)
        dq = np.empty(n)
        assert box_qp(H, g, q, lo, hi, dq, step_workspace(n))
        ref = qpsolvers.solve_qp(H, -g, lb=lo - q, ub=hi - q, solver="daqp")
        np.testing.assert_allclose(dq, ref, atol=1e-7)
        assert np.all(q + dq >= lo - 1e-12) and np.all(q + dq <= hi + 1e-12)
        active += int(np.any(np.isclose(q + dq, lo) | np.isclose(q + dq, hi)))
    assert active > 100  # most cases have active bounds, so the active-set logic is exercised


@pytest.mark.parametrize("backend", [b for b in INSTALLED if b != "builtin"])
def test_differential_backends_respect_velocity_limits(models: dict[str, RobotModel], backend: str) -> None:
    model = models["ur5"]
    Q = smooth_joint_path(model, np.random.default_rng(4), 15, waypoints=2)
    dt = 0.5 * float((np.abs(np.diff(Q, axis=0)).max(axis=0) / model.velocity_limit).max())  # half the speed needed
    res = solve_sequence(
        model, model.fk_batch(Q), backend=backend, q_init=Q[0], options=IKOptions(dt=dt, avoid_self_collision=False)
    )
    res.check()
    assert (np.abs(np.diff(res.q, axis=0)) <= model.velocity_limit * dt + 1e-12).all()
    assert not res.converged.all()


def test_q_init_outside_limits_is_clipped_with_a_warning(models: dict[str, RobotModel]) -> None:
    model = models["panda"]
    q0 = model.neutral()
    q0[3] = 0.5  # above joint 4's upper limit (-0.0698)
    with pytest.warns(UserWarning, match="outside the joint limits"):
        res = solve_sequence(model, model.fk(model.neutral())[None], q_init=q0, options=NO_COLL)
    assert model.within_limits(res.q).all() and res.converged.all()
