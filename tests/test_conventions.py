"""Quaternion order, pose helpers and the keypoint table."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rwsdk import conventions as cv

finite = st.floats(-10, 10, allow_nan=False, allow_infinity=False)


def test_quaternion_order_is_scalar_first():
    # 90 degrees about z: (w, x, y, z) = (cos 45, 0, 0, sin 45)
    q = np.array([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])
    R = cv.quat_to_matrix(q)
    np.testing.assert_allclose(R @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(cv.quat_xyzw_to_wxyz([0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)]), q)
    np.testing.assert_allclose(cv.quat_wxyz_to_xyzw(q), [0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)])


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, (5, 4), elements=finite).filter(lambda a: (np.linalg.norm(a, axis=1) > 1e-3).all()))
def test_matrix_quaternion_round_trip(q):
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    R = cv.quat_to_matrix(q)
    q2 = cv.matrix_to_quat(R)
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
    T = cv.pose_from_quat(t, q / np.linalg.norm(q))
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
