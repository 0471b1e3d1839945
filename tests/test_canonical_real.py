"""The canonical frame on the real recordings bundled with the project."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import rwsdk
from rwsdk.conventions import WRIST

DATA = Path(__file__).parent / "data"
pytest.importorskip("rwsdk_readers", reason="the first-party readers distribution is not installed")


def test_cmu_walk_faces_forward_along_y_with_the_floor_at_zero():
    demo = rwsdk.load_demo(DATA / "bvh_cmu" / "131_01.bvh", reader="bvh")
    canon, frame = rwsdk.canonicalize(demo)
    assert frame.method == "body"
    root = canon.body.positions[:, 0]
    travel = root[-1] - root[0]
    assert travel[1] > 2.0 and abs(travel[1]) > 2.5 * abs(travel[0])  # the walk goes forward (+y)
    assert abs(canon.body.positions[0, :, 2].min()) < 1e-9  # origin on the floor at the first frame
    assert abs(canon.body.positions[..., 2].min()) < 0.06  # feet never far below the floor


def test_hot3d_origin_is_the_approached_object():
    demo = rwsdk.load_demo(DATA / "hot3d" / "P0003_c701bd11", reader="hot3d")
    canon, frame = rwsdk.canonicalize(demo)
    assert frame.method == "approach" and frame.object is not None
    obj = canon.object(frame.object)
    np.testing.assert_allclose(obj.positions[frame.origin_frame], 0.0, atol=1e-12)
    hand = canon.hand(frame.dominant_hand)
    # the dominant wrist sits on the -y side of the object before the salient frame (it approaches along +y)
    assert hand.keypoints[: frame.origin_frame + 1, WRIST, 1].mean() < 0
    back = rwsdk.decanonicalize(canon)
    np.testing.assert_allclose(back.hand("left").keypoints, demo.hand("left").keypoints, atol=1e-12)


def test_wrist_relative_keypoints_without_object_use_the_documented_fallback():
    path = Path(rwsdk.__file__).parent / "samples" / "mediapipe_right_hand" / "right_hand_keypoints.npy"
    _, frame = rwsdk.canonicalize(rwsdk.load_demo(path, reader="mediapipe"))
    assert frame.method == "world_heading" and frame.object is None
