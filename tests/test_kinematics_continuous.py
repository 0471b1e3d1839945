"""URDF ``continuous`` joints in RobotModel, on the Kinova Jaco2 (j2s6s200) of example-robot-data: joints 1, 4
and 6 are continuous (Pinocchio RUBZ, q = (cos, sin)). The caller's coordinate is the angle, unbounded;
FK is checked against the full Pinocchio model (and yourdfpy), the compiled chain and Jacobian against
Pinocchio, and the built-in IK follows several turns without clamping or 2 pi jumps."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

pytest.importorskip("pinocchio", reason="the robotics extra (pin) is not installed")

from rwsdk.errors import MissingDependencyError, UnsupportedJointError
from rwsdk.kinematics import RobotModel, example_robot, example_robot_data_dir

try:
    example_robot_data_dir()
except MissingDependencyError as exc:
    pytest.skip(f"example-robot-data is not installed: {exc}", allow_module_level=True)

KINOVA = "kinova_description/robots/kinova.urdf"
EE = "j2s6s200_end_effector"
CONTINUOUS = ("j2s6s200_joint_1", "j2s6s200_joint_4", "j2s6s200_joint_6")
POSE = np.array([0.3, 2.6, 1.9, 0.4, 2.1, -0.5])
"""A configuration away from the straight-arm singularity (joints 1, 4, 6 aligned) [rad]."""


@pytest.fixture(scope="module")
def kinova() -> RobotModel:
    return RobotModel.from_file(example_robot(KINOVA), ee_frame=EE)


def _samples(model: RobotModel, rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 6) configurations; continuous joints anywhere in [-4 pi, 4 pi]."""
    lo, hi = model.sampling_bounds()
    return rng.uniform(lo, hi, (n, model.nq)) + 2 * np.pi * rng.integers(-1, 2, (n, model.nq)) * model.continuous


def _full_fk(q: np.ndarray, model: RobotModel) -> np.ndarray:
    """TCP pose from the file's full Pinocchio model, continuous joints set as (cos, sin) by hand."""
    import pinocchio as pin

    full = pin.buildModelFromUrdf(str(example_robot(KINOVA)))
    data = full.createData()
    qf = np.array(pin.neutral(full))
    for name, v in zip(model.joint_names, q, strict=True):
        j = full.joints[full.getJointId(name)]
        assert (j.nq == 2) == (name in CONTINUOUS)
        qf[j.idx_q : j.idx_q + j.nq] = (np.cos(v), np.sin(v)) if j.nq == 2 else v
    pin.framesForwardKinematics(full, data, qf)
    return data.oMf[full.getFrameId(EE)].homogeneous


def test_continuous_joints_are_controlled_by_angle_without_limits(kinova: RobotModel) -> None:
    assert tuple(np.array(kinova.joint_names)[kinova.continuous]) == CONTINUOUS
    assert np.all(np.isneginf(kinova.lower[kinova.continuous])) and np.all(np.isposinf(kinova.upper[kinova.continuous]))
    assert np.all(np.isfinite(kinova.lower[~kinova.continuous]))
    np.testing.assert_allclose(kinova.velocity_limit, [0.628318530718] * 3 + [0.837758040957] * 3)
    lo, hi = kinova.sampling_bounds()
    np.testing.assert_array_equal(lo[kinova.continuous], -np.pi)
    np.testing.assert_array_equal(hi[kinova.continuous], np.pi)
    assert kinova.within_limits(POSE + 20.0 * kinova.continuous)
    np.testing.assert_array_equal(kinova.neutral()[kinova.continuous], 0.0)
    q = np.array([7.0, 2.0, 2.0, -9.0, 2.0, 13.0])
    qp = kinova.to_pin(q)
    assert qp.shape == (9,)
    back = kinova.from_pin(qp)
    np.testing.assert_allclose(np.cos(back - q), 1.0, atol=1e-12)
    assert np.all(np.abs(back[kinova.continuous]) <= np.pi)


def test_fk_matches_the_full_pinocchio_model_and_yourdfpy(kinova: RobotModel) -> None:
    rng = np.random.default_rng(3)
    Q = _samples(kinova, rng, 12)
    assert np.abs(Q[:, kinova.continuous]).max() > 2 * np.pi
    for q in Q:
        np.testing.assert_allclose(kinova.fk(q), _full_fk(q, kinova), atol=1e-12)
    yourdfpy = pytest.importorskip("yourdfpy")
    urdf = yourdfpy.URDF.load(
        str(example_robot(KINOVA)), load_meshes=False, build_collision_scene_graph=False, load_collision_meshes=False
    )
    for q in Q[:4]:
        urdf.update_cfg(dict(zip(kinova.joint_names, q, strict=True)))
        np.testing.assert_allclose(kinova.fk(q), urdf.get_transform(EE, urdf.base_link), atol=1e-9)


def test_compiled_chain_and_jacobian_match_pinocchio(kinova: RobotModel) -> None:
    from scipy.spatial.transform import Rotation

    from rwsdk.kinematics.chain_kernels import fk_numba, jacobian_numba

    eps = 1e-6
    for q in _samples(kinova, np.random.default_rng(4), 6):
        np.testing.assert_allclose(fk_numba(kinova.chain, q), kinova.fk(q), atol=1e-12)
        J = kinova.jacobian(q)
        np.testing.assert_allclose(jacobian_numba(kinova.chain, q), J, atol=1e-12)
        for i in range(kinova.nq):
            dq = np.eye(kinova.nq)[i] * eps
            Tp, Tm = kinova.fk(q + dq), kinova.fk(q - dq)
            np.testing.assert_allclose((Tp[:3, 3] - Tm[:3, 3]) / (2 * eps), J[:3, i], atol=1e-6)
            w = Rotation.from_matrix(Tp[:3, :3] @ Tm[:3, :3].T).as_rotvec() / (2 * eps)
            np.testing.assert_allclose(w, J[3:, i], atol=1e-6)


def test_ik_follows_several_turns_without_clamping_or_jumps(kinova: RobotModel) -> None:
    from rwsdk.ik import solve_sequence

    turns = np.array([2.5, 0.0, 0.0, 0.0, 0.0, -1.5]) * 2 * np.pi
    Q = np.linspace(POSE, POSE + turns, 150)
    res = solve_sequence(kinova, kinova.fk_batch(Q), q_init=POSE).check()
    assert res.converged.all()
    assert np.abs(np.diff(res.q, axis=0)).max() < 0.2  # about 0.1 rad per frame: no 2 pi jump
    np.testing.assert_allclose(res.q[-1], Q[-1], atol=1e-3)  # 2.5 turns: beyond any +-2 pi stand-in limit
    assert res.q[-1, 0] > 4 * np.pi


@pytest.mark.parametrize("target_q", [(-1.258, 2.783, 0.491, -2.361, 4.035, 0.925), (-0.089, 4.95, 5.581, -0.893, 3.516, -1.119)])
def test_restarts_pick_the_turn_next_to_the_previous_frame(kinova: RobotModel, target_q: tuple[float, ...]) -> None:
    from rwsdk.ik import IKOptions, solve_sequence

    q_init = POSE + np.array([4, 0, 0, -2, 0, 2]) * np.pi  # two turns away from the seeds' [-pi, pi]
    target = kinova.fk(np.array(target_q))[None]
    alone = solve_sequence(kinova, target, q_init=q_init, options=IKOptions(seeds=0))
    assert not alone.converged[0]  # the warm start fails here: the restart seeds decide
    res = solve_sequence(kinova, target, q_init=q_init, options=IKOptions(seeds=16)).check()
    assert res.converged[0]
    assert np.all(np.abs(res.q[0] - q_init)[kinova.continuous] <= np.pi + 1e-9)


def test_locked_continuous_joint_and_pickle(kinova: RobotModel) -> None:
    five = RobotModel.from_file(example_robot(KINOVA), ee_frame=EE, joints=kinova.joint_names[:5], locked={CONTINUOUS[2]: 1.2})
    assert five.locked_values == {CONTINUOUS[2]: 1.2}
    q = POSE[:5]
    np.testing.assert_allclose(five.fk(q), kinova.fk(np.r_[q, 1.2]), atol=1e-12)
    again = pickle.loads(pickle.dumps(kinova))
    np.testing.assert_array_equal(again.continuous, kinova.continuous)
    np.testing.assert_allclose(again.fk(POSE + 6.0 * kinova.continuous), kinova.fk(POSE + 6.0 * kinova.continuous), atol=1e-15)


@pytest.mark.parametrize("backend", ["pink", "mink", "placo"])
def test_differential_backends_refuse_continuous_joints_by_name(kinova: RobotModel, backend: str) -> None:
    from rwsdk.errors import BackendUnavailableError
    from rwsdk.ik import available_backends, solve_sequence

    if not available_backends()[backend].installed:
        pytest.skip(f"IK backend {backend} is not installed")
    with pytest.raises(BackendUnavailableError, match=r"j2s6s200_joint_1.*builtin"):
        solve_sequence(kinova, kinova.fk(POSE)[None], backend=backend)


def test_a_spherical_joint_is_still_refused(tmp_path) -> None:
    urdf = tmp_path / "ball.urdf"
    urdf.write_text(
        '<robot name="ball"><link name="base"/><link name="tip"/>'
        '<joint name="ball" type="floating"><parent link="base"/><child link="tip"/></joint></robot>'
    )
    with pytest.raises(UnsupportedJointError, match="ball"):
        RobotModel.from_file(urdf, ee_frame="tip")
