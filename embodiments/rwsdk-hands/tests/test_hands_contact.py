"""The contact-preserving term: a fingertip touching an object mesh stays on its surface, not inside."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rwsdk.core.object import ObjectTrack
from rwsdk.errors import ValidationError

from hands_testlib import contact_hysteresis, embodiment, sample_demo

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


def _human_mask(emb, demo) -> np.ndarray:
    """Analytic contact of the human tips with the ball: signed gap |h - c| - R through the documented hysteresis."""
    sd = emb.side_spec
    human = demo.hands[0].keypoints[:, [sd.points[i].keypoint for i in emb.tip_indices]]
    return contact_hysteresis(np.linalg.norm(human - demo.objects[0].poses[:, None, :3, 3], axis=-1) - RADIUS)


def test_contact_tips_stay_on_the_ball() -> None:
    emb = embodiment("allegro-right")
    demo = _demo_with_ball()
    human = demo.hands[0].keypoints[:, 8] - demo.objects[0].poses[:, :3, 3]
    np.testing.assert_allclose(np.linalg.norm(human, axis=1), RADIUS, atol=1e-12)  # the human index tip touches
    plain = emb.retarget(demo, objective="vector", contact=False)
    kept = emb.retarget(demo, objective="vector", contact=True)
    mask = _human_mask(emb, demo)
    assert mask[:, 1].all()  # the index tip at every frame (tips: thumb, index, middle, ring)
    m = kept.metadata["hand_metrics"]
    assert abs(int(mask.sum()) - m["contact_tips"]) <= 0.01 * m["contact_tips"], (mask.sum(), m["contact_tips"])  # facets
    gap_plain = _tip_gaps(emb, plain, demo)[mask]  # by Pinocchio FK and the analytic ball, not the solver's numbers
    gap_kept = _tip_gaps(emb, kept, demo)[mask]
    assert np.abs(gap_plain).max() > 0.02, np.abs(gap_plain).max()  # without the term the tips leave the ball
    assert np.abs(gap_kept).max() < 0.005, np.abs(gap_kept).max()  # with it they stay on it (icosphere facets: < 1 mm)
    # the solver's own number agrees (its contact set may differ from the analytic one by the few facet-border pairs)
    assert abs(m["tip_surface_mean_m"] - float(np.maximum(gap_kept, 0.0).mean())) < 5e-4
    assert m["fingertip_err_mean_m"] < 0.015


def test_object_half_spaces_keep_tips_out_of_the_object() -> None:
    emb = embodiment("inspire-right")
    demo = _demo_with_ball()
    free = emb.retarget(demo, objective="vector", contact=True, contact_passes=0)
    kept = emb.retarget(demo, objective="vector", contact=True)
    depth_free = max(0.0, -float(_tip_gaps(emb, free, demo).min()))  # by Pinocchio FK and the analytic ball
    depth_kept = max(0.0, -float(_tip_gaps(emb, kept, demo).min()))
    assert depth_free > 0.01, depth_free  # without the half-spaces the fingers enter the ball
    assert depth_kept < 0.002, depth_kept
    for traj, depth in ((free, depth_free), (kept, depth_kept)):  # the solver's own number agrees (icosphere facets)
        assert abs(traj.metadata["hand_metrics"]["object_penetration_max_m"] - depth) < 5e-4


def test_contact_is_on_by_default_where_a_mesh_is() -> None:
    emb = embodiment("inspire-right")
    demo = _demo_with_ball()
    auto = emb.retarget(demo, objective="vector")
    on = emb.retarget(demo, objective="vector", contact=True)
    np.testing.assert_array_equal(auto.q, on.q)
    assert "tip_surface_max_m" in auto.metadata["hand_metrics"]
    assert "tip_surface_max_m" not in emb.retarget(sample_demo(), objective="vector").metadata["hand_metrics"]  # no mesh
    with pytest.raises(ValidationError, match="contact"):
        emb.retarget(demo, contact="yes")


def test_no_mesh_no_contact() -> None:
    emb = embodiment("inspire-right")
    m = emb.retarget(sample_demo(), objective="vector", contact=True).metadata["hand_metrics"]
    assert m["contact_tips"] == 0 and m["contact_frames"] == 0 and m["object_penetration_max_m"] == 0.0
    assert m["tip_surface_max_m"] is None and m["contact_err_mean_m"] is None and m["palm_offset_max_m"] == 0.0
