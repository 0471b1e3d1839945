"""rwsdk augmenters: hand mirror and DemoGen-style trajectory augmentation, each checked by replay."""

from rwsdk_augment.check import AugmentationRejected, ReplayOutcome, acting_hand, keep_replayable, replay_outcomes
from rwsdk_augment.holds import Holds, find_holds
from rwsdk_augment.visual import render_randomization

__all__ = [
    "AugmentationRejected", "Holds", "ReplayOutcome", "acting_hand", "find_holds", "keep_replayable", "render_randomization",
    "replay_outcomes",
]  # fmt: skip
