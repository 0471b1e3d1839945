"""Boundary checks shared by the estimators: frame, hand side, usable frames, option names."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import HAND_SIDES
from rwsdk.core import HandTrack, HOIDemo, ObjectTrack
from rwsdk.errors import FrameMismatchError, ValidationError

ALLOWED_FRAMES = ("canonical", "world")


def check_options(estimator: str, options: dict[str, Any], allowed: Iterable[str]) -> None:
    """Unknown keyword options are an error (never silently ignored)."""
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise ValidationError(f"{estimator}.estimate options", "names among " + ", ".join(sorted(allowed)), ", ".join(unknown))


def hand_of(demo: HOIDemo, side: str, estimator: str) -> HandTrack:
    """The demo's ``side`` hand, after checking the frame and that some frame is usable."""
    if not isinstance(demo, HOIDemo):
        raise ValidationError(f"{estimator}.estimate demo", "an rwsdk.HOIDemo", type(demo).__name__)
    if demo.frame not in ALLOWED_FRAMES:
        raise FrameMismatchError(" or ".join(ALLOWED_FRAMES), demo.frame, estimator)
    if side not in HAND_SIDES:
        raise ValidationError(f"{estimator}.estimate side", "'left' or 'right'", repr(side))
    hand = demo.hand(side)
    if not usable(hand).any():
        raise ValidationError(
            f"HandTrack({side}).valid", "at least one frame with all 21 keypoints valid", f"0 of {hand.num_frames} frames"
        )
    return hand


def usable(hand: HandTrack) -> NDArray[np.bool_]:
    """(T,) frames where the hand is valid with all 21 keypoints present."""
    return hand.complete


def nearest_object(demo: HOIDemo, points: NDArray[np.float64], ok: NDArray[np.bool_], radius: float) -> ObjectTrack | None:
    """The object whose position comes closest to ``points`` (T, 3) on frames ``ok`` & object valid,
    if that closest distance is below ``radius`` [m]; else None."""
    best, best_d = None, np.inf
    for o in demo.objects:
        m = ok & o.valid
        if not m.any():
            continue
        d = float(np.min(np.linalg.norm(o.positions[m] - points[m], axis=1)))
        if d < best_d:
            best, best_d = o, d
    return best if best_d < radius else None
