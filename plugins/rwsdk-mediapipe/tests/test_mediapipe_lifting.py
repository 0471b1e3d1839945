"""Metric 3D with a known camera: intrinsics alone (pinhole fit) and intrinsics + depth maps."""

from __future__ import annotations

import numpy as np
import pytest
from mediapipe_testlib import CLIP, CLIP_SIZE, clip_intrinsics, project
from rwsdk_mediapipe.assemble import build_demo
from rwsdk_mediapipe.lifting import PALM, pixels
from rwsdk_mediapipe.runner import run_worker

import rwsdk
from rwsdk.conventions import WRIST
from rwsdk.errors import ShapeError, ValidationError

FRAMES = 10
PARAMS = {
    "max_num_hands": 2,
    "model_complexity": 1,
    "min_detection_confidence": 0.5,
    "min_tracking_confidence": 0.5,
    "static_image_mode": False,
    "max_frames": FRAMES,
}


@pytest.fixture(scope="module")
def raw(mp_env):
    return run_worker(mp_env, CLIP, PARAMS, progress=False)


def _uv_of_right_hand(raw) -> np.ndarray:
    slot = np.argmax(np.where(raw.label == 0, raw.score, -1), axis=1)  # MediaPipe "Left" = right hand
    return pixels(raw.image_landmarks[np.arange(raw.num_frames), slot], raw.width, raw.height)


def test_intrinsics_lift_reprojects_onto_the_2d_landmarks(raw):
    K = clip_intrinsics()
    demo = build_demo(raw, np.arange(FRAMES) / 30.0, intrinsics=K)
    h = demo.hand("right")
    assert demo.frame == "camera" and demo.provenance["lifting"] == "intrinsics"
    uv = _uv_of_right_hand(raw)
    reproj = np.linalg.norm(project(K, h.keypoints) - uv, axis=-1)
    assert reproj.mean() < 8.0  # measured 4.2 px on 640x360; a wrong translation is off by tens of px
    z = h.keypoints[:, WRIST, 2]
    assert (0.2 < z).all() and (z < 1.5).all()  # a hand at arm's length [m]
    canon = rwsdk.canonicalize(demo)[0].hand("right").keypoints  # lifted through the level camera
    assert np.isfinite(canon[h.valid]).all()


def test_depth_lift_puts_the_palm_on_the_depth_surface(raw):
    K = clip_intrinsics()
    w, hgt = CLIP_SIZE
    depth = np.full((FRAMES, hgt, w), 0.55)
    depth[3] = 0.0  # frame 3 has no depth: it must become invalid, not be filled in
    demo = build_demo(raw, np.arange(FRAMES) / 30.0, intrinsics=K, depth=depth)
    h = demo.hand("right")
    assert demo.provenance["lifting"] == "depth"
    assert not h.valid[3] and np.isnan(h.keypoints[3]).all()
    assert demo.provenance["hands_found"]["right"]["frames_without_depth_at_the_palm"] == 1
    ok = h.valid
    palm_z = h.keypoints[ok][:, list(PALM), 2]
    assert abs(np.median(palm_z) - 0.55) < 0.005
    uv = _uv_of_right_hand(raw)[ok]
    reproj = np.linalg.norm(project(K, h.keypoints[ok]) - uv, axis=-1).mean(axis=1)
    assert reproj.max() < 8.0  # measured 4.7-5.5 px; a 1 cm lateral error is ~9 px here


def test_depth_options_are_checked(tmp_path):
    est = rwsdk.get_plugin("estimator", "mediapipe_hands")
    with pytest.raises(ValidationError, match="intrinsics"):
        est.estimate(CLIP, depth=np.zeros((2, 3, 4)))
    with pytest.raises(ShapeError, match=r"\(3, 360, 640\)"):  # one depth map per decoded frame, video-sized
        est.estimate(CLIP, depth=np.ones((2, 360, 640)), intrinsics=clip_intrinsics(), max_frames=3)
    with pytest.raises(ShapeError, match="intrinsics"):
        est.estimate(CLIP, intrinsics=np.eye(2))
