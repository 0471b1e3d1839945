"""HaMeR / WiLoR keypoint dumps: camera-frame keypoints, left-hand mirroring, gaps and duplicates."""

from __future__ import annotations

import numpy as np
import pytest
from rwsdk_adapters import HamerWilorReader

import rwsdk
from rwsdk.errors import FileFormatError


def _dump(path, rng, flipped: bool, **extra):
    kp = rng.normal(0.0, 0.04, (4, 21, 3))
    cam = np.c_[rng.uniform(-0.2, 0.2, (4, 2)), rng.uniform(0.3, 0.9, 4)]
    arrays = {
        "frame": np.array([0, 2, 2, 1]),
        "is_right": np.array([1, 1, 1, 0]),
        "pred_keypoints_3d": kp,
        "pred_cam_t_full": cam,
        "left_flipped_back": np.bool_(flipped),
        "score": np.array([0.9, 0.4, 0.8, 0.7]),
    } | extra
    np.savez(path, **arrays)
    return kp, cam


def test_keypoints_are_put_in_the_camera_frame_with_gaps_and_best_crop(tmp_path):
    p = tmp_path / "hamer_out.npz"
    kp, cam = _dump(p, np.random.default_rng(21), flipped=True, focal_length=np.float64(5000.0), img_size=np.array([640, 480]))
    assert rwsdk.find_reader(p) == "hamer_wilor"
    demo = HamerWilorReader().read(p, fps=10.0)
    assert demo.frame == "camera" and demo.num_frames == 3
    right, left = demo.hand("right"), demo.hand("left")
    assert right.valid.tolist() == [True, False, True] and left.valid.tolist() == [False, True, False]
    np.testing.assert_allclose(right.keypoints[0], kp[0] + cam[0])
    np.testing.assert_allclose(right.keypoints[2], kp[2] + cam[2])  # score 0.8 beats 0.4 in frame 2
    assert np.isnan(right.keypoints[1]).all() and right.confidence[2] == pytest.approx(0.8)
    np.testing.assert_allclose(left.keypoints[1], kp[3] + cam[3])
    np.testing.assert_allclose(demo.camera.intrinsics, [[5000.0, 0, 320], [0, 5000.0, 240], [0, 0, 1]])


def test_raw_left_hand_output_is_unmirrored(tmp_path):
    p = tmp_path / "raw.npz"
    kp, cam = _dump(p, np.random.default_rng(22), flipped=False)
    left = HamerWilorReader().read(p).hand("left")
    expected = kp[3] * np.array([-1.0, 1.0, 1.0]) + cam[3]
    np.testing.assert_allclose(left.keypoints[1], expected)
    right = HamerWilorReader().read(p).hand("right")
    np.testing.assert_allclose(right.keypoints[0], kp[0] + cam[0])  # right hands are never mirrored


def test_missing_or_misshaped_arrays_are_named(tmp_path):
    p = tmp_path / "bad.npz"
    np.savez(p, frame=np.array([0]), pred_keypoints_3d=np.zeros((1, 21, 3)), pred_cam_t_full=np.zeros((1, 3)))
    with pytest.raises(FileFormatError, match="missing arrays"):
        HamerWilorReader().read(p)
    _dump(p, np.random.default_rng(23), flipped=True, pred_cam_t_full=np.zeros((4, 2)))
    with pytest.raises(FileFormatError, match=r"pred_cam_t_full: expected shape \(4, 3\)"):
        HamerWilorReader().read(p)
