"""The output of the grasp-state estimators."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rwsdk.core import Segment
from rwsdk.errors import ValidationError
from rwsdk_grasp.temporal import clean_runs, closure_from_state, state_segments


@dataclass(frozen=True, eq=False)
class GraspState:
    """Grasp state g(t) of one hand over T frames.

    Attributes:
        closed: (T,) bool, the hand holds (``hold`` segments).
        closure: (T,) in [0, 1], ``closed`` with linear ramps (0 open, 1 closed).
        segments: ``hold`` / ``open`` :class:`rwsdk.Segment` covering [0, T).
        source: ``"object"`` (object motion) or ``"pinch"`` (pinch aperture).
        object: name of the object used, or None.
        signal: (T,) the per-frame signal thresholded (object speed [m/s] or pinch aperture [1]).
    """

    closed: NDArray[np.bool_]
    closure: NDArray[np.float64]
    segments: tuple[Segment, ...]
    source: str
    object: str | None
    signal: NDArray[np.float64]

    @property
    def grasp_frames(self) -> list[int]:
        """First frame of every hold."""
        return [s.start for s in self.segments if s.label == "hold"]


def seconds_to_frames(field: str, seconds: float, fps: float) -> int:
    """Durations [s] -> whole frames (at least 0); a negative or NaN duration is an error."""
    if not (np.isfinite(seconds) and seconds >= 0):
        raise ValidationError(field, "a duration >= 0 s", repr(seconds))
    return round(seconds * fps)


def finish(
    closed: NDArray[np.bool_],
    fps: float,
    min_hold: float,
    min_gap: float,
    ramp_frames: int,
    side: str,
    obj: str | None,
    source: str,
    signal: NDArray[np.float64],
) -> GraspState:
    """Clean the raw state (min durations in seconds), add ramps and segments."""
    if ramp_frames < 0:
        raise ValidationError(f"grasp_state_{source}.ramp_frames", "an integer >= 0", repr(ramp_frames))
    fps = fps if fps > 0 else 30.0
    closed = clean_runs(closed, seconds_to_frames("min_hold", min_hold, fps), seconds_to_frames("min_gap", min_gap, fps))
    return GraspState(closed, closure_from_state(closed, ramp_frames), state_segments(closed, side, obj), source, obj, signal)
