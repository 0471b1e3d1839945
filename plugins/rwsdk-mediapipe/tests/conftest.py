"""Session fixtures: the isolated MediaPipe environment (built once, cached in the default cache
directory across sessions) and the estimator's output on the bundled clip (computed once)."""

from __future__ import annotations

import pytest
from mediapipe_testlib import CLIP
from rwsdk_mediapipe import MediaPipeHands, ensure_environment


@pytest.fixture(scope="session")
def mp_env():
    """The ready environment; the first session on a machine builds it (about 20-70 s, needs PyPI)."""
    return ensure_environment()


@pytest.fixture(scope="session")
def clip_demo(mp_env):
    """The clip through the estimator with default options (RGB only, wrist-relative)."""
    return MediaPipeHands().estimate(CLIP)
