"""The contact-preserving term: a fingertip touching an object mesh stays on its surface, not inside."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rwsdk.core.object import ObjectTrack

from hands_testlib import embodiment, sample_demo


def _demo_with_ball(radius: float = 0.03):
    """The real recording plus a ball (trimesh icosphere) whose surface passes through the human index tip."""
    trimesh = pytest.importorskip("trimesh")
    demo = sample_demo()
    kp = demo.hands[0].keypoints
    poses = np.tile(np.eye(4), (len(kp), 1, 1))
    poses[:, :3, 3] = kp[:, 8] + [radius, 0.0, 0.0]  # +x: the palm side of the fingertip (wrist frame = demo frame here)
    ball = ObjectTrack("ball", demo.timestamps, poses, mesh=trimesh.creation.icosphere(subdivisions=3, radius=radius))
    return dataclasses.replace(demo, objects=(ball,))


def test_contact_targets_pull_touching_tips_to_the_surface() -> None:
    emb = embodiment("allegro-right")
    demo = _demo_with_ball()
    off = emb.retarget(demo, objective="vector", contact=True, contact_weight=0.0).metadata["hand_metrics"]
    on = emb.retarget(demo, objective="vector", contact=True, contact_weight=20.0).metadata["hand_metrics"]
    assert on["contact_tips"] == off["contact_tips"] >= 621  # the index tip touches at every frame
    assert on["contact_err_mean_m"] < 0.8 * off["contact_err_mean_m"]
    assert on["fingertip_err_mean_m"] < 0.015


def test_object_half_spaces_keep_tips_out_of_the_object() -> None:
    emb = embodiment("inspire-right")
    demo = _demo_with_ball()
    free = emb.retarget(demo, objective="vector", contact=True, contact_passes=0).metadata["hand_metrics"]
    kept = emb.retarget(demo, objective="vector", contact=True).metadata["hand_metrics"]
    assert free["object_penetration_max_m"] > 0.01  # without the half-spaces the fingers enter the ball
    assert kept["object_penetration_max_m"] < 0.003


def test_no_mesh_no_contact() -> None:
    emb = embodiment("inspire-right")
    m = emb.retarget(sample_demo(), objective="vector", contact=True).metadata["hand_metrics"]
    assert m["contact_tips"] == 0 and m["contact_err_mean_m"] is None and m["object_penetration_max_m"] == 0.0
