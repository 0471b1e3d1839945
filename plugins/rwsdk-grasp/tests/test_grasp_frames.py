"""The two gripper constructions on hand-computed keypoints, orthonormality, equivariance, signs."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from grasp_testlib import canonical
from rwsdk_grasp.frames import blend_poses, construction_poses, orthonormalize
from rwsdk_grasp.gripper_pose import GripperPoseEstimator
from scipy.spatial.transform import Rotation

import rwsdk
from rwsdk.conventions import make_pose, transform_points
from rwsdk.synthetic import generate_pick_and_place, real_hand_shapes


def hand_keypoints() -> np.ndarray:
    """A (1, 21, 3) hand with hand-picked wrist, MCPs and tips (the rest at plausible places)."""
    kp = np.zeros((1, 21, 3))
    kp[0, :] = [0.0, 0.05, 0.0]
    kp[0, 0] = [0.0, 0.0, 0.0]  # wrist
    kp[0, 2] = [0.03, 0.03, 0.0]  # thumb MCP
    kp[0, 4] = [0.05, 0.07, 0.02]  # thumb tip
    kp[0, 5] = [0.03, 0.09, 0.0]  # index MCP
    kp[0, 8] = [0.03, 0.13, 0.03]  # index tip
    kp[0, 13] = [-0.02, 0.08, 0.0]  # ring MCP
    return kp


def test_whole_hand_construction_exact():
    kp = hand_keypoints()
    W, _ = construction_poses(kp, "right", d_z=0.02)
    x = np.array([-0.02, 0.08, 0.0]) / np.hypot(0.02, 0.08)  # ring MCP - wrist
    z = np.array([0.0, 0.0, 1.0])  # (i - w) x (r - w) = (0, 0, 0.03*0.08 + 0.09*0.02)
    y = np.cross(z, x)
    o = (kp[0, 0] + kp[0, 5] + kp[0, 13]) / 3
    np.testing.assert_allclose(W[0, :3, :3], np.stack([x, y, z], axis=1), atol=1e-15)
    np.testing.assert_allclose(W[0, :3, 3], o + 0.02 * z, atol=1e-15)
    Wl, _ = construction_poses(kp, "left", d_z=0.02)  # the left hand flips the palm normal
    np.testing.assert_allclose(Wl[0, :3, 2], -z, atol=1e-15)
    np.testing.assert_allclose(Wl[0, :3, 0], x, atol=1e-15)


def test_finger_only_construction_exact():
    kp = hand_keypoints()
    _, F = construction_poses(kp, "right", d_z=0.0)
    d = np.array([0.0, 0.04, 0.03])  # index tip - index MCP
    e = np.array([0.0, 0.06, 0.0])  # index MCP - thumb MCP
    z = d / 0.05
    y = np.cross(d, e) / np.linalg.norm(np.cross(d, e))  # = (-1, 0, 0)
    np.testing.assert_allclose(y, [-1.0, 0.0, 0.0], atol=1e-15)
    # y agrees with the whole-hand y of this hand? whole-hand y = z_w x x_w
    x_w = np.array([-0.02, 0.08, 0.0]) / np.hypot(0.02, 0.08)
    y_w = np.cross([0.0, 0.0, 1.0], x_w)
    sign = 1.0 if y @ y_w >= 0 else -1.0
    np.testing.assert_allclose(F[0, :3, 2], z, atol=1e-15)
    np.testing.assert_allclose(F[0, :3, 1], sign * y, atol=1e-15)
    np.testing.assert_allclose(F[0, :3, 0], np.cross(sign * y, z), atol=1e-15)
    np.testing.assert_allclose(F[0, :3, 3], [0.04, 0.1, 0.025], atol=1e-15)


@pytest.mark.parametrize("side", ["right", "left"])
def test_real_shapes_give_proper_rotations_and_equivariance(side):
    rng = np.random.default_rng(7)
    kp = real_hand_shapes() * ([1, -1, 1] if side == "left" else 1)
    W, F = construction_poses(kp, side, d_z=0.04)
    for P in (W, F):
        R = P[:, :3, :3]
        np.testing.assert_allclose(np.swapaxes(R, 1, 2) @ R, np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
        np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    T = make_pose(Rotation.random(random_state=rng.integers(1 << 31)).as_matrix(), rng.normal(size=3))
    W2, F2 = construction_poses(transform_points(T, kp), side, d_z=0.04)
    np.testing.assert_allclose(W2, T @ W, atol=1e-12)
    np.testing.assert_allclose(F2, T @ F, atol=1e-12)
    # the two constructions name the same y: mostly within 90 deg, never flipped by the per-frame rule
    assert (np.einsum("ti,ti->t", W[:, :3, 1], F[:, :3, 1]) >= 0).all()
    # the left hand is the mirror image: palm normal mirrored, not flipped
    if side == "left":
        Wr, _ = construction_poses(real_hand_shapes(), "right", d_z=0.04)
        np.testing.assert_allclose(W[:, :3, 2], Wr[:, :3, 2] * [1, -1, 1], atol=1e-12)


def test_batch_equals_per_frame():
    kp = real_hand_shapes()[::37]
    W, F = construction_poses(kp, "right", 0.04)
    for i in range(len(kp)):
        Wi, Fi = construction_poses(kp[i : i + 1], "right", 0.04)
        np.testing.assert_allclose(Wi[0], W[i], atol=1e-15)
        np.testing.assert_allclose(Fi[0], F[i], atol=1e-15)


def test_degenerate_and_nan_frames_stay_nan():
    kp = np.repeat(hand_keypoints(), 3, axis=0)
    kp[1, 13] = kp[1, 5] * 2.0  # ring MCP collinear with wrist and index MCP: no palm normal
    kp[2] = np.nan
    W, F = construction_poses(kp, "right", 0.0)
    assert np.isfinite(W[0]).all() and np.isnan(W[1, :3]).all() and np.isnan(W[2, :3]).all() and np.isnan(F[2, :3]).all()


def test_orthonormalize_and_blend():
    rng = np.random.default_rng(3)
    R = Rotation.random(5, random_state=4).as_matrix()
    noisy = R + rng.normal(scale=1e-3, size=R.shape)
    Q = orthonormalize(noisy)
    np.testing.assert_allclose(np.swapaxes(Q, 1, 2) @ Q, np.broadcast_to(np.eye(3), Q.shape), atol=1e-12)
    assert np.abs(Q - R).max() < 5e-3
    A = make_pose(R, rng.normal(size=(5, 3)))
    B = make_pose(Rotation.random(5, random_state=5).as_matrix(), rng.normal(size=(5, 3)))
    half = blend_poses(A, B, np.full(5, 0.5))
    ang_a = Rotation.from_matrix(np.swapaxes(A[:, :3, :3], 1, 2) @ half[:, :3, :3]).magnitude()
    ang_b = Rotation.from_matrix(np.swapaxes(half[:, :3, :3], 1, 2) @ B[:, :3, :3]).magnitude()
    np.testing.assert_allclose(ang_a, ang_b, atol=1e-9)  # the geodesic midpoint
    np.testing.assert_allclose(half[:, :3, 3], 0.5 * (A[:, :3, 3] + B[:, :3, 3]), atol=1e-15)
    np.testing.assert_array_equal(blend_poses(A, B, np.zeros(5)), A)
    np.testing.assert_array_equal(blend_poses(A, B, np.ones(5)), B)


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_whole_hand_z_points_to_the_object(side, seed):
    demo = canonical(seed, side=side)
    g, r = demo.provenance["grasp_frame"], demo.provenance["release_frame"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = GripperPoseEstimator().estimate(demo, side=side, gesture="whole_hand")
    assert out.z_sign == 1.0
    to_obj = demo.objects[0].positions[g:r] - demo.hands[0].keypoints[g:r, [0, 5, 13]].mean(axis=1)
    cos = np.einsum("ti,ti->t", out.poses[g:r, :3, 2], to_obj) / np.linalg.norm(to_obj, axis=1)
    assert cos.min() > 0.9


def test_object_flips_z_for_a_mislabelled_hand():
    demo = generate_pick_and_place(0, side="right")
    wrong = demo.replace(hands=(rwsdk.HandTrack("left", demo.timestamps, demo.hands[0].keypoints),), segments=())
    with pytest.warns(UserWarning, match="mislabelled"):
        out = GripperPoseEstimator().estimate(wrong, side="left", gesture="whole_hand")
    ref = GripperPoseEstimator().estimate(demo, side="right", gesture="whole_hand")
    assert out.z_sign == -1.0
    np.testing.assert_allclose(out.poses[:, :3, 2], ref.poses[:, :3, 2], atol=1e-12)
