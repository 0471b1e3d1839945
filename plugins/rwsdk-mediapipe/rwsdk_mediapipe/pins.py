"""The exact package set of the isolated MediaPipe environment, and the key that names it.

``mediapipe==0.10.21`` is the last wheel that ships the hand-landmark model (legacy
``mediapipe.solutions.hands``). It needs ``numpy<2``; rwsdk's own stack (pinocchio) needs numpy 2,
so the model runs in a separate virtual environment built from these pins.

The set is installed with ``pip install --no-deps --only-binary=:all:``: exactly these wheels and
nothing else. It is the closure of what ``import mediapipe`` and ``solutions.hands`` load, found by
resolving ``mediapipe==0.10.21`` and removing what the hand solution never imports (jax, jaxlib,
scipy, sentencepiece, ml_dtypes, opt_einsum). ``opencv-python-headless`` stands in for the
``opencv-contrib-python`` that mediapipe declares: same ``cv2`` module and video decoding, no GUI
libraries (no libGL needed). 4.11.0.86 is the last OpenCV release built against numpy 1.
"""

from __future__ import annotations

from typing import Final

from rwsdk.plugins import isolated_env

MEDIAPIPE_VERSION: Final = "0.10.21"

PINS: Final = (
    "mediapipe==0.10.21",
    "numpy==1.26.4",
    "opencv-python-headless==4.11.0.86",
    "protobuf==4.25.9",
    "absl-py==2.5.1",
    "attrs==26.1.0",
    "flatbuffers==25.12.19",
    "matplotlib==3.11.2",
    "contourpy==1.3.3",
    "cycler==0.12.1",
    "fonttools==4.69.1",
    "kiwisolver==1.5.1",
    "packaging==26.4",
    "pillow==13.0.0",
    "pyparsing==3.3.3",
    "python-dateutil==4.0.0",
    "tzdata==2026.6",
    "sounddevice==0.5.6",
    "cffi==2.1.1",
    "pycparser==3.12",
)
"""Exact requirement lines of the environment."""

SUPPORTED_PYTHONS: Final = ((3, 9), (3, 10), (3, 11), (3, 12))
"""CPython versions for which mediapipe 0.10.21 publishes wheels."""

WORKER_PROTOCOL: Final = 1
"""Version of the parent <-> worker protocol (see ``_worker.py``); part of the environment key."""


KEY_EXTRA: Final = (f"protocol={WORKER_PROTOCOL}",)
"""What the environment key hashes beside the pins, interpreter and platform."""


def env_key(python_tag: str, platform_tag: str, pins: tuple[str, ...] = PINS) -> str:
    """12 hex digits of SHA-256 over the sorted pins, the interpreter tag (``cp311``), the platform and the worker
    protocol (:func:`rwsdk.plugins.isolated_env.env_key`)."""
    return isolated_env.env_key(pins, python_tag, platform_tag, KEY_EXTRA)


def env_name(python_tag: str, platform_tag: str, pins: tuple[str, ...] = PINS) -> str:
    """Directory name of the environment: ``mediapipe-0.10.21-<key>``."""
    return f"mediapipe-{MEDIAPIPE_VERSION}-{env_key(python_tag, platform_tag, pins)}"
