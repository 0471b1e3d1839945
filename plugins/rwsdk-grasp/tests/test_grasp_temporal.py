"""Hysteresis (no flicker), run cleaning, closure ramps and the pose jump at gesture switches."""

from __future__ import annotations

import numpy as np
import pytest
from grasp_testlib import position_steps, rotation_steps
from rwsdk_grasp import GripperPoseEstimator
from rwsdk_grasp.temporal import clean_runs, closure_from_state, hysteresis_labels, runs, state_segments, two_level_hysteresis

from rwsdk.synthetic import generate_pick_and_place


def test_hysteresis_labels_by_hand():
    raw = np.array([0, 0, 1, 0, 0, 1, 1, 1, 0, 1, 1, 0, 0, 0])
    ok = np.ones(len(raw), bool)
    out = hysteresis_labels(raw, ok, 3)
    np.testing.assert_array_equal(out, [0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 0, 0, 0])
    np.testing.assert_array_equal(hysteresis_labels(raw, ok, 1), raw)
    ok[8] = False  # an invalid frame is skipped (its code does not count) and takes the current class
    out = hysteresis_labels(raw, ok, 3)
    np.testing.assert_array_equal(out, [0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 0, 0, 0])
    flicker = np.array([0, 0, 1, 0, 1, 0, 1, 0, 1, 0])  # alternating codes never confirm a switch
    np.testing.assert_array_equal(hysteresis_labels(flicker, np.ones(10, bool), 2), np.zeros(10))


def test_runs_cleaning_two_level_and_ramps():
    m = np.array([0, 1, 1, 0, 1, 1, 1, 1, 0, 0, 0, 1, 0], bool)
    assert runs(m) == [(1, 3), (4, 8), (11, 12)]
    np.testing.assert_array_equal(clean_runs(m, min_on=3, min_gap=2), [0, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0])
    on = np.array([0, 0, 0, 1, 0, 0, 0, 0, 0], bool)
    stay = np.array([0, 1, 1, 1, 1, 0, 1, 1, 0], bool)
    np.testing.assert_array_equal(two_level_hysteresis(on, stay), [0, 1, 1, 1, 1, 0, 0, 0, 0])
    c = closure_from_state(np.array([0, 0, 0, 1, 1, 0, 0, 0], bool), 2)
    np.testing.assert_allclose(c, [0, 1 / 3, 2 / 3, 1, 1, 2 / 3, 1 / 3, 0])
    segs = state_segments(np.array([0, 1, 1, 0], bool), "right", "box")
    assert [(s.label, s.start, s.end) for s in segs] == [("open", 0, 1), ("hold", 1, 3), ("open", 3, 4)]


@pytest.mark.parametrize("side", ["right", "left"])
def test_no_flicker_on_noisy_keypoints(side):
    demo = generate_pick_and_place(0, side=side, grasp="finger_only", keypoint_noise=0.004)
    out = GripperPoseEstimator().estimate(demo, side=side)
    raw = out.raw_gesture[out.raw_gesture >= 0]
    raw_switches = np.count_nonzero(np.diff(raw))
    switches = np.count_nonzero(np.diff(out.gesture))
    assert raw_switches >= 6, raw_switches  # the raw classifier does flicker on these frames
    assert switches == 2  # one grasp, one release
    unfiltered = GripperPoseEstimator().estimate(demo, side=side, k_hysteresis=1)
    assert np.count_nonzero(np.diff(unfiltered.gesture)) == raw_switches


@pytest.mark.parametrize("speed", [1.0, 2.5])
@pytest.mark.parametrize("side", ["right", "left"])
def test_pose_jump_at_gesture_switches(speed, side):
    demo = generate_pick_and_place(1, side=side, grasp="finger_only", speed=speed)
    blended = GripperPoseEstimator().estimate(demo, side=side)
    hard = GripperPoseEstimator().estimate(demo, side=side, blend_frames=0)
    switches = np.flatnonzero(np.diff(blended.gesture)) + 1
    assert len(switches) == 2
    near = np.zeros(demo.num_frames - 1, bool)
    for s in switches:
        near[max(s - 6, 0) : s + 6] = True
    jump_rot, jump_pos = rotation_steps(hard.poses)[near].max(), position_steps(hard.poses)[near].max()
    rot, pos = rotation_steps(blended.poses)[near].max(), position_steps(blended.poses)[near].max()
    away_rot, away_pos = rotation_steps(blended.poses)[~near].max(), position_steps(blended.poses)[~near].max()
    assert jump_rot > 0.4 and jump_pos > 0.05  # switching construction without blending jumps
    assert rot < jump_rot / 3 and pos < jump_pos / 2
    assert rot < 0.2 + away_rot and pos < 0.02 + away_pos


def test_pose_smoothing_on_noisy_keypoints():
    clean = generate_pick_and_place(2)
    noisy = generate_pick_and_place(2, keypoint_noise=0.002)
    ref = GripperPoseEstimator().estimate(clean).poses
    raw = GripperPoseEstimator().estimate(noisy).poses
    smooth = GripperPoseEstimator().estimate(noisy, smooth_frames=7).poses
    assert rotation_steps(smooth).max() < rotation_steps(raw).max() / 3
    err = lambda P: np.linalg.norm(P[:, :3, 3] - ref[:, :3, 3], axis=1).mean()  # noqa: E731
    assert err(smooth) < err(raw)
    np.testing.assert_array_equal(GripperPoseEstimator().estimate(noisy, smooth_frames=1).poses, raw)
    R = smooth[:, :3, :3]
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
