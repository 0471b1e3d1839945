"""estimate_batch: several videos through one worker process, each equal to estimate() of it alone."""

from __future__ import annotations

import numpy as np
import pytest
from mediapipe_testlib import CLIP, CLIP_FRAMES, ZERO_FRAMES
from rwsdk_mediapipe import MediaPipeHands
from rwsdk_mediapipe.estimator import SAMPLE_CLIP
from rwsdk_mediapipe.isolated_env import find_environment

from rwsdk.conformance.compare import differences
from rwsdk.errors import FileFormatError, ValidationError


def test_batch_equals_single_for_every_video(clip_demo):
    outs = MediaPipeHands().estimate_batch([CLIP, CLIP])
    assert len(outs) == 2
    for out in outs:
        assert out.num_frames == CLIP_FRAMES
        assert differences(clip_demo, out, ignore_timing=True) == []


def test_batch_errors_name_the_bad_video(mp_env):
    with pytest.raises(FileFormatError, match=r"zero_frames\.avi"):
        MediaPipeHands().estimate_batch([CLIP, ZERO_FRAMES])
    with pytest.raises(ValidationError, match="depth"):
        MediaPipeHands().estimate_batch([CLIP, CLIP], depth=np.zeros((81, 360, 640)), intrinsics=np.eye(3))
    assert MediaPipeHands().estimate_batch([]) == []


def test_conformance_declaration_points_at_the_real_clip(mp_env):
    decl = MediaPipeHands().conformance
    assert find_environment() is not None and "unavailable" not in decl
    assert decl["samples"] == [SAMPLE_CLIP] and SAMPLE_CLIP.samefile(CLIP)
    assert "capabilities" not in decl and MediaPipeHands.capabilities == {"sample_input", "batch"}  # declared on the class
