"""Per-hand tracks over time."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import HAND_SIDES, NUM_HAND_KEYPOINTS
from rwsdk.core.validation import (
    as_array,
    check_choice,
    check_finite,
    check_length,
    check_poses,
    check_range,
    check_timestamps,
    filled,
)


@dataclass(frozen=True, eq=False)
class HandTrack:
    """One human hand over T frames.

    Attributes:
        side: ``"left"`` or ``"right"``.
        timestamps: (T,) [s], strictly increasing.
        keypoints: (T, 21, 3) [m], MediaPipe / OpenPose order, in the owning demo's frame.
            Frames with ``valid == False`` may hold NaN: missing data stays missing.
        valid: (T,) bool, True where the tracker produced this frame.
        confidence: (T,) in [0, 1]; defaults to ``valid`` as 1.0 / 0.0.
        keypoint_valid: optional (T, 21) bool, per keypoint, for trackers that give only some
            points (e.g. wrist and palm); a keypoint is present where ``valid & keypoint_valid``.
        wrist_pose: optional (T, 4, 4) wrist pose in the demo's frame (NaN allowed on invalid
            frames). Readers that know the wrist frame fill it; otherwise it is None.
        mano_pose: optional (T, P) MANO pose parameters as the source gave them.
        mano_betas: optional (10,) MANO shape parameters.
    """

    side: str
    timestamps: NDArray[np.float64]
    keypoints: NDArray[np.float64]
    valid: NDArray[np.bool_] | None = None
    confidence: NDArray[np.float64] | None = None
    keypoint_valid: NDArray[np.bool_] | None = None
    wrist_pose: NDArray[np.float64] | None = None
    mano_pose: NDArray[np.float64] | None = None
    mano_betas: NDArray[np.float64] | None = field(default=None)

    def __post_init__(self) -> None:
        name = f"HandTrack({self.side}).%s"
        check_choice(name % "side", self.side, HAND_SIDES)
        t = as_array(name % "timestamps", self.timestamps, (None,))
        check_timestamps(name % "timestamps", t)
        n = len(t)
        kp = as_array(name % "keypoints", self.keypoints, (None, NUM_HAND_KEYPOINTS, 3), n=n)
        valid = as_array(name % "valid", np.ones(n, bool) if self.valid is None else self.valid, (None,), bool, n=n)
        kv = as_array(
            name % "keypoint_valid",
            np.ones((n, NUM_HAND_KEYPOINTS), bool) if self.keypoint_valid is None else self.keypoint_valid,
            (None, NUM_HAND_KEYPOINTS),
            bool,
        )
        check_length(name % "keypoint_valid", kv, n)
        check_finite(name % "keypoints", np.where((valid[:, None] & kv)[..., None], kp, 0.0))
        object.__setattr__(self, "keypoint_valid", kv)
        conf = as_array(name % "confidence", valid.astype(float) if self.confidence is None else self.confidence, (None,), n=n)
        check_range(name % "confidence", conf, 0.0, 1.0, valid)
        object.__setattr__(self, "timestamps", t)
        object.__setattr__(self, "keypoints", kp)
        object.__setattr__(self, "valid", valid)
        object.__setattr__(self, "confidence", conf)
        if self.wrist_pose is not None:
            wp = as_array(name % "wrist_pose", self.wrist_pose, (None, 4, 4), n=n)
            check_poses(name % "wrist_pose", wp, valid)
            object.__setattr__(self, "wrist_pose", wp)
        if self.mano_pose is not None:
            mp = as_array(name % "mano_pose", self.mano_pose, (None, None), n=n)
            check_finite(name % "mano_pose", mp, valid)
            object.__setattr__(self, "mano_pose", mp)
        if self.mano_betas is not None:
            b = as_array(name % "mano_betas", self.mano_betas, (None,))
            check_finite(name % "mano_betas", b)
            object.__setattr__(self, "mano_betas", b)

    @property
    def num_frames(self) -> int:
        return len(self.timestamps)

    @property
    def num_valid(self) -> int:
        """Frames where the tracker produced this hand."""
        return int(filled(self.valid, "HandTrack.valid").sum())

    @property
    def complete(self) -> NDArray[np.bool_]:
        """(T,) frames where all 21 keypoints are present."""
        return filled(self.valid, "HandTrack.valid") & filled(self.keypoint_valid, "HandTrack.keypoint_valid").all(axis=1)
