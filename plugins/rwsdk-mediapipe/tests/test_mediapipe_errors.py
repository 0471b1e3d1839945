"""Unreadable videos and bad options give typed errors from rwsdk.errors."""

from __future__ import annotations

import pytest
from mediapipe_testlib import CLIP, CLIP_REF, ZERO_FRAMES
from rwsdk_mediapipe import MediaPipeHands

from rwsdk.errors import FileFormatError, ValidationError


def test_missing_file_is_a_file_format_error_before_any_work(tmp_path):
    with pytest.raises(FileFormatError, match="no such file") as info:
        MediaPipeHands().estimate(tmp_path / "nope.mp4", cache_dir=tmp_path / "never-built")
    assert info.value.path.endswith("nope.mp4")
    assert not (tmp_path / "never-built").exists()


def test_directory_and_empty_file_are_rejected(tmp_path):
    with pytest.raises(FileFormatError, match="not a regular file"):
        MediaPipeHands().estimate(tmp_path)
    empty = tmp_path / "empty.mp4"
    empty.write_bytes(b"")
    with pytest.raises(FileFormatError, match="empty file"):
        MediaPipeHands().estimate(empty)


@pytest.mark.usefixtures("mp_env")
@pytest.mark.parametrize("payload", ["text", "npy"])
def test_a_file_that_is_not_a_video(tmp_path, payload):
    bad = tmp_path / "clip.mp4"
    bad.write_bytes(b"this is not a video\n" * 50 if payload == "text" else CLIP_REF.read_bytes())
    with pytest.raises(FileFormatError, match="not a readable video") as info:
        MediaPipeHands().estimate(bad)
    assert info.value.path == str(bad)


@pytest.mark.usefixtures("mp_env")
def test_a_container_with_zero_frames():
    with pytest.raises(FileFormatError, match="zero decodable frames"):
        MediaPipeHands().estimate(ZERO_FRAMES)


@pytest.mark.parametrize(
    ("options", "field"),
    [
        ({"model_complexity": 3}, "model_complexity"),
        ({"max_num_hands": 0}, "max_num_hands"),
        ({"min_detection_confidence": 1.5}, "min_detection_confidence"),
        ({"hand_scale": -1.0}, "hand_scale"),
        ({"mirrored": "yes"}, "mirrored"),
        ({"fps": 0}, "fps"),
        ({"colour": "red"}, "options"),
    ],
)
def test_bad_options_name_the_option(options, field):
    with pytest.raises(ValidationError, match=field):
        MediaPipeHands().estimate(CLIP, **options)


def test_source_must_be_a_path():
    with pytest.raises(ValidationError, match="video file path"):
        MediaPipeHands().estimate(42)
