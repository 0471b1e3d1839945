"""rwsdk augmenters: hand mirror and DemoGen-style trajectory augmentation, each checked by replay."""

from rwsdk_augment.check import AugmentationRejected, acting_hand, keep_replayable
from rwsdk_augment.visual import render_randomization

__all__ = ["AugmentationRejected", "acting_hand", "keep_replayable", "render_randomization"]
