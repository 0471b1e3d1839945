"""Quaternion order, pose helpers and the keypoint table."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rwsdk import conventions as cv

finite = st.floats(-10, 10, allow_nan=False, allow_infinity=False)


def test_quaternion_order_is_scalar_first():
    # 90 degrees about z: (w, x, y, z) = (cos 45, 0, 0, sin 45)
    q = np.array([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])
    R = cv.quat_wxyz_to_matrix(q)
    np.testing.assert_allclose(R @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(cv.quat_xyzw_to_wxyz([0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)]), q)
    np.testing.assert_allclose(cv.quat_wxyz_to_xyzw(q), [0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)])


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, (5, 4), elements=finite).filter(lambda a: (np.linalg.norm(a, axis=1) > 1e-3).all()))
def test_matrix_quaternion_round_trip(q):
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    R = cv.quat_wxyz_to_matrix(q)
    q2 = cv.matrix_to_quat_wxyz(R)
    assert (q2[:, 0] >= 0).all()
    # same rotation up to sign
    np.testing.assert_allclose(np.abs(np.sum(q * q2, axis=1)), 1.0, atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(
    arrays(np.float64, (4,), elements=finite).filter(lambda a: np.linalg.norm(a) > 1e-3),
    arrays(np.float64, (3,), elements=finite),
    arrays(np.float64, (7, 3), elements=finite),
)
def test_pose_inverse_and_transform(q, t, p):
    T = cv.pose_from_quat_wxyz(t, q / np.linalg.norm(q))
    Ti = cv.invert_pose(T)
    np.testing.assert_allclose(Ti @ T, np.eye(4), atol=1e-12)
    np.testing.assert_allclose(cv.transform_points(Ti, cv.transform_points(T, p)), p, atol=1e-9)


def test_batched_transform_points_per_frame():
    rng = np.random.default_rng(0)
    T = np.stack([cv.make_pose(np.eye(3), rng.normal(size=3)) for _ in range(4)])
    p = rng.normal(size=(4, 21, 3))
    out = cv.transform_points(T, p)
    np.testing.assert_allclose(out, p + T[:, None, :3, 3])
    np.testing.assert_allclose(cv.transform_points(T, p[:, 0]), p[:, 0] + T[:, :3, 3])


def test_keypoint_table():
    assert len(cv.HAND_KEYPOINT_NAMES) == cv.NUM_HAND_KEYPOINTS == 21
    assert cv.HAND_KEYPOINT_NAMES[cv.INDEX_TIP] == "index_tip"
    assert cv.HAND_KEYPOINT_NAMES[cv.RING_MCP] == "ring_mcp"
    assert [cv.HAND_KEYPOINT_NAMES[i] for i in cv.FINGERTIPS] == ["thumb_tip", "index_tip", "middle_tip", "ring_tip", "pinky_tip"]


def test_normalize_never_returns_zero_vectors():
    out = cv.normalize(np.array([[3.0, 0, 4.0], [0, 0, 0]]))
    np.testing.assert_allclose(out[0], [0.6, 0, 0.8])
    assert np.isnan(out[1]).all()


def test_no_rotation_helper_name_hides_its_quaternion_order():
    names = [n for n in dir(cv) if "quat" in n and callable(getattr(cv, n))]
    assert names and all("wxyz" in n or "xyzw" in n for n in names), names


def _rotations(n: int, seed: int, max_angle: float = np.pi):
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    angle = rng.uniform(0.0, max_angle, n)
    return Rotation.from_rotvec(axis * angle[:, None]).as_matrix(), angle


def test_rotation_angle_is_accurate_near_zero_and_pi():
    R, angle = _rotations(200, 1)
    np.testing.assert_allclose(cv.rotation_angle(R), angle, atol=1e-12)
    tiny, _ = _rotations(5, 2, max_angle=0.0)  # identity
    np.testing.assert_array_equal(cv.rotation_angle(tiny), 0.0)
    from scipy.spatial.transform import Rotation

    small = Rotation.from_rotvec([[1e-9, 0.0, 0.0], [0.0, 0.0, np.pi - 1e-9]]).as_matrix()
    np.testing.assert_allclose(cv.rotation_angle(small), [1e-9, np.pi - 1e-9], rtol=1e-6)  # arccos gives 0 / pi


def test_pose_errors_per_frame_and_nan_targets():
    R, angle = _rotations(6, 3)
    rng = np.random.default_rng(4)
    targets = np.stack([cv.make_pose(np.eye(3), rng.normal(size=3)) for _ in range(6)])
    offset = rng.normal(size=(6, 3))
    reached = cv.make_pose(R, targets[:, :3, 3] + offset)
    targets[5] = np.nan
    pos, rot = cv.pose_errors(reached, targets)
    np.testing.assert_allclose(pos[:5], np.linalg.norm(offset[:5], axis=1), atol=1e-12)
    np.testing.assert_allclose(rot[:5], angle[:5], atol=1e-12)
    assert np.isnan(pos[5]) and np.isnan(rot[5])


def test_compiled_twins_agree_with_the_numpy_helpers():
    pytest.importorskip("numba")
    from rwsdk.kinematics import rotation_kernels as rk

    R, _ = _rotations(40, 5, max_angle=np.pi - 1e-3)
    q_wxyz = cv.matrix_to_quat_wxyz(R)
    e = np.empty(6)
    target = cv.make_pose(np.eye(3), [0.1, -0.2, 0.3])
    for k in range(len(R)):
        x, y, z, w = cv.quat_wxyz_to_xyzw(q_wxyz[k])
        np.testing.assert_allclose(rk.quat_xyzw_to_matrix(x, y, z, w), R[k], atol=1e-12)
        np.testing.assert_allclose(rk.matrix_to_quat_xyzw(R[k]), cv.quat_wxyz_to_xyzw(q_wxyz[k]), atol=1e-12)
        np.testing.assert_allclose(rk.exp3(rk.log3(R[k])), R[k], atol=1e-9)
        ang = rk.pose_error(R[k], np.zeros(3), target, e)
        _, rot = cv.pose_errors(cv.make_pose(R[k], np.zeros(3)), target)
        np.testing.assert_allclose([ang, np.linalg.norm(e[3:])], [rot, rot], atol=1e-7)
        np.testing.assert_allclose(e[:3], target[:3, 3])
