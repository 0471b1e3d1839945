"""The estimator on the bundled real clip: tracks, validity, handedness, accuracy, round trips."""

from __future__ import annotations

import numpy as np
import pytest
from mediapipe_testlib import CLIP, CLIP_FRAMES, CLIP_REF, CLIP_SIZE, HAND_FRAMES
from rwsdk_mediapipe import MediaPipeHands, estimate_video
from rwsdk_mediapipe.compare import bone_lengths, wrist_aligned_errors

import rwsdk
from rwsdk.conventions import MIDDLE_MCP, WRIST


def test_one_right_hand_valid_on_hand_frames_and_nan_on_black_frames(clip_demo):
    assert [h.side for h in clip_demo.hands] == ["right"]  # MediaPipe says "Left": unmirrored footage
    h = clip_demo.hand("right")
    assert h.num_frames == CLIP_FRAMES
    assert h.valid[:HAND_FRAMES].all() and not h.valid[HAND_FRAMES:].any()
    assert np.isnan(h.keypoints[HAND_FRAMES:]).all() and np.isnan(h.wrist_pose[HAND_FRAMES:]).all()
    assert (h.confidence[HAND_FRAMES:] == 0).all() and (h.confidence[:HAND_FRAMES] > 0.5).all()
    np.testing.assert_allclose(clip_demo.timestamps, np.arange(CLIP_FRAMES) / 30.0)
    assert clip_demo.provenance["hands_found"]["right"]["detected_frames"] == HAND_FRAMES


def test_keypoints_match_the_recorded_ones_up_to_wrist_rotation(clip_demo):
    ref = np.load(CLIP_REF).astype(float)
    err = wrist_aligned_errors(clip_demo.hand("right").keypoints[:HAND_FRAMES], ref)
    per_frame = err.mean(axis=1)
    assert np.isfinite(err).all()
    assert per_frame.mean() < 3e-3 and per_frame.max() < 8e-3  # measured 1.2 mm / 3.0 mm
    bl = np.abs(bone_lengths(clip_demo.hand("right").keypoints[:HAND_FRAMES]) - bone_lengths(ref))
    assert bl.mean() < 2e-3


def test_rgb_only_output_is_wrist_relative_in_a_level_camera_world(clip_demo):
    h = clip_demo.hand("right")
    assert clip_demo.frame == "world" and clip_demo.provenance["lifting"] == "wrist_relative"
    kp = h.keypoints[h.valid]
    np.testing.assert_array_equal(kp[:, WRIST], 0.0)
    size = np.linalg.norm(kp[:, MIDDLE_MCP], axis=1)
    assert 0.06 < size.min() and size.max() < 0.12  # an adult hand's wrist -> middle MCP [m]
    assert (kp[:, MIDDLE_MCP, 2] > 0.03).all()  # fingers up in the image -> +z in the level-camera world
    wp = h.wrist_pose[h.valid]
    R = wp[:, :3, :3]
    np.testing.assert_allclose(R @ np.swapaxes(R, 1, 2), np.broadcast_to(np.eye(3), R.shape), atol=1e-9)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-9)
    x_axis = kp[:, MIDDLE_MCP] / size[:, None]
    np.testing.assert_allclose(R[:, :, 0], x_axis, atol=1e-9)


def test_canonicalize_uses_the_documented_world_heading_fallback(clip_demo):
    canon, frame = rwsdk.canonicalize(clip_demo)
    assert frame.method == "world_heading" and frame.dominant_hand == "right"
    h = canon.hand("right")
    np.testing.assert_allclose(h.keypoints[h.valid][:, WRIST], 0.0, atol=1e-12)


def test_mirrored_footage_keeps_mediapipe_labels():
    demo = MediaPipeHands().estimate(CLIP, mirrored=True, max_frames=8)
    assert [h.side for h in demo.hands] == ["left"] and demo.num_frames == 8
    assert "mirrored=True" in demo.provenance["handedness"]


def test_estimate_video_saves_natively_and_reloads_identically(tmp_path):
    out = tmp_path / "demo.npz"
    demo = estimate_video(CLIP, out=out, max_frames=12, model_complexity=0)
    back = rwsdk.load(out)
    np.testing.assert_array_equal(back.hand("right").keypoints, demo.hand("right").keypoints)
    np.testing.assert_array_equal(back.hand("right").valid, demo.hand("right").valid)
    assert back.provenance["mediapipe_settings"]["model_complexity"] == 0
    assert (back.camera.width, back.camera.height) == CLIP_SIZE


def test_registry_finds_the_estimator_with_its_inputs():
    est = rwsdk.get_plugin("estimator", "mediapipe_hands")
    assert est.name == "mediapipe_hands" and est.inputs == ("video",)
    assert callable(est.estimate)


def test_progress_bar_is_shown_when_asked(capsys):
    MediaPipeHands().estimate(CLIP, max_frames=20, progress=True)
    err = capsys.readouterr().err
    assert "mediapipe right_hand_clip.mp4" in err and "20/20" in err


@pytest.mark.parametrize("scale", [0.8, 1.25])
def test_hand_scale_scales_the_hand(clip_demo, scale):
    demo = MediaPipeHands().estimate(CLIP, max_frames=5, hand_scale=scale)
    a = demo.hand("right").keypoints
    b = clip_demo.hand("right").keypoints[:5]
    np.testing.assert_allclose(a, scale * b, atol=1e-9)
