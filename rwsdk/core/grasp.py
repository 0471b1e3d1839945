"""Gripper-level canonical action of one hand."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import HAND_SIDES
from rwsdk.core.demo import Segment
from rwsdk.core.validation import as_array, check_choice, check_poses, check_range, check_timestamps
from rwsdk.errors import ValidationError

GESTURES = ("whole_hand", "finger_only")


@dataclass(frozen=True, eq=False)
class GraspAction:
    """Per-frame gripper action derived from one hand.

    Attributes:
        side: hand side it came from.
        timestamps: (T,) [s].
        ee_poses: (T, 4, 4) gripper pose T_g(t) in the demo's frame (z: approach axis,
            y: closing direction), NaN allowed where ``valid`` is False.
        closure: (T,) in [0, 1]; 0 open, 1 closed.
        gesture: (T,) int codes into :data:`GESTURES`.
        valid: (T,) bool.
        segments: ``hold`` / ``open`` segments derived from ``closure``.
        frame: frame of ``ee_poses`` (same vocabulary as :class:`rwsdk.core.demo.HOIDemo`).
        metadata: what the estimator did that a user may want to know (JSON-ready), e.g.
            ``closing_alignment`` (:mod:`rwsdk_grasp.align`); the arm embodiments copy it into the
            trajectory's metadata.
    """

    side: str
    timestamps: NDArray[np.float64]
    ee_poses: NDArray[np.float64]
    closure: NDArray[np.float64]
    gesture: NDArray[np.int64] | None = None
    valid: NDArray[np.bool_] | None = None
    segments: tuple[Segment, ...] = ()
    frame: str = "canonical"
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        f = f"GraspAction({self.side}).%s"
        check_choice(f % "side", self.side, HAND_SIDES)
        t = as_array(f % "timestamps", self.timestamps, (None,))
        check_timestamps(f % "timestamps", t)
        n = len(t)
        valid = as_array(f % "valid", np.ones(n, bool) if self.valid is None else self.valid, (None,), bool, n=n)
        poses = as_array(f % "ee_poses", self.ee_poses, (None, 4, 4), n=n)
        check_poses(f % "ee_poses", poses, valid)
        closure = as_array(f % "closure", self.closure, (None,), n=n)
        check_range(f % "closure", closure, 0.0, 1.0, valid)
        gesture = as_array(f % "gesture", np.zeros(n, int) if self.gesture is None else self.gesture, (None,), np.int64, n=n)
        if ((gesture < 0) | (gesture >= len(GESTURES))).any():
            raise ValidationError(
                f % "gesture", f"codes in [0, {len(GESTURES) - 1}] ({', '.join(GESTURES)})", repr(np.unique(gesture))
            )
        for s in self.segments:
            if s.end > n:
                raise ValidationError(f % "segments", f"end <= {n}", repr(s))
        for name, val in (("timestamps", t), ("valid", valid), ("ee_poses", poses), ("closure", closure), ("gesture", gesture)):
            object.__setattr__(self, name, val)
        object.__setattr__(self, "segments", tuple(self.segments))
        if not isinstance(self.metadata, dict):
            raise ValidationError(f % "metadata", "a dict", type(self.metadata).__name__)

    @property
    def num_frames(self) -> int:
        return len(self.timestamps)
