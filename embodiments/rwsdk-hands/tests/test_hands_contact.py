"""The contact-preserving term: a fingertip touching an object mesh stays on its surface, not inside."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rwsdk.core.object import ObjectTrack

from hands_testlib import embodiment, sample_demo

RADIUS = 0.03  # [m] the ball of _demo_with_ball


def _demo_with_ball(radius: float = RADIUS):
    """The real recording plus a ball (trimesh icosphere) whose surface passes through the human index tip."""
    trimesh = pytest.importorskip("trimesh")
    demo = sample_demo()
    kp = demo.hands[0].keypoints
    poses = np.tile(np.eye(4), (len(kp), 1, 1))
    poses[:, :3, 3] = kp[:, 8] + [radius, 0.0, 0.0]  # +x: the palm side of the fingertip (wrist frame = demo frame here)
    ball = ObjectTrack("ball", demo.timestamps, poses, mesh=trimesh.creation.icosphere(subdivisions=3, radius=radius))
    return dataclasses.replace(demo, objects=(ball,))


def _robot_tips(emb, traj) -> np.ndarray:
    """(T, F, 3) [m] robot fingertip points in the demo frame, independently of the solver's kernels and metrics:
    Pinocchio FK of the trajectory's q (``emb.points``) placed by its palm poses (``ee_poses``, floating wrist)."""
    local = emb.points(np.asarray(traj.q))[:, emb.tip_indices]  # palm frame
    ee = np.asarray(traj.ee_poses)
    return np.einsum("tij,tkj->tki", ee[:, :3, :3], local) + ee[:, None, :3, 3]


def _tip_gaps(emb, traj, demo) -> np.ndarray:
    """(T, F) [m] signed gap of each robot fingertip sphere to the ball (negative: inside): |p - c| - R - radius."""
    radii = np.array([emb.side_spec.points[i].radius for i in emb.tip_indices])
    return np.linalg.norm(_robot_tips(emb, traj) - demo.objects[0].poses[:, None, :3, 3], axis=-1) - RADIUS - radii


def _contact_targets(emb, demo, threshold: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
    """Analytic contact targets: where a human fingertip is within ``threshold`` of the ball's surface, the robot
    tip sphere's centre belongs on the ball's normal through the human tip, its radius out: c + (R + radius) n.
    Returns the mask (T, F) and the targets (T, F, 3) [m] in the demo frame (the distance is unsigned, as in the
    solver's closest-surface query)."""
    sd = emb.side_spec
    human = demo.hands[0].keypoints[:, [sd.points[i].keypoint for i in emb.tip_indices]]
    d = human - demo.objects[0].poses[:, None, :3, 3]
    dist = np.linalg.norm(d, axis=-1)
    radii = np.array([sd.points[i].radius for i in emb.tip_indices])
    targets = demo.objects[0].poses[:, None, :3, 3] + (RADIUS + radii)[None, :, None] * d / dist[..., None]
    return np.abs(dist - RADIUS) < threshold, targets


def test_contact_targets_pull_touching_tips_to_the_surface() -> None:
    emb = embodiment("allegro-right")
    demo = _demo_with_ball()
    human = demo.hands[0].keypoints[:, 8] - demo.objects[0].poses[:, :3, 3]
    np.testing.assert_allclose(np.linalg.norm(human, axis=1), RADIUS, atol=1e-12)  # the human index tip touches
    t_off = emb.retarget(demo, objective="vector", contact=True, contact_weight=0.0)
    t_on = emb.retarget(demo, objective="vector", contact=True, contact_weight=20.0)
    mask, targets = _contact_targets(emb, demo)
    assert mask[:, 1].all()  # the index tip at every frame (tips: thumb, index, middle, ring)
    solver = t_on.metadata["hand_metrics"]["contact_tips"]
    assert solver == t_off.metadata["hand_metrics"]["contact_tips"]
    assert abs(int(mask.sum()) - solver) <= 0.005 * solver, (mask.sum(), solver)  # icosphere facets vs the sphere
    err_off = np.linalg.norm(_robot_tips(emb, t_off) - targets, axis=-1)[mask].mean()  # by FK, not the metrics
    err_on = np.linalg.norm(_robot_tips(emb, t_on) - targets, axis=-1)[mask].mean()
    assert err_on < 0.8 * err_off, (err_on, err_off)
    assert t_on.metadata["hand_metrics"]["fingertip_err_mean_m"] < 0.015


def test_object_half_spaces_keep_tips_out_of_the_object() -> None:
    emb = embodiment("inspire-right")
    demo = _demo_with_ball()
    free = emb.retarget(demo, objective="vector", contact=True, contact_passes=0)
    kept = emb.retarget(demo, objective="vector", contact=True)
    depth_free = max(0.0, -float(_tip_gaps(emb, free, demo).min()))  # by Pinocchio FK and the analytic ball
    depth_kept = max(0.0, -float(_tip_gaps(emb, kept, demo).min()))
    assert depth_free > 0.01, depth_free  # without the half-spaces the fingers enter the ball
    assert depth_kept < 0.003, depth_kept
    for traj, depth in ((free, depth_free), (kept, depth_kept)):  # the solver's own number agrees (icosphere facets)
        assert abs(traj.metadata["hand_metrics"]["object_penetration_max_m"] - depth) < 5e-4


def test_no_mesh_no_contact() -> None:
    emb = embodiment("inspire-right")
    m = emb.retarget(sample_demo(), objective="vector", contact=True).metadata["hand_metrics"]
    assert m["contact_tips"] == 0 and m["contact_err_mean_m"] is None and m["object_penetration_max_m"] == 0.0
