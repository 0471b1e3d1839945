"""rwsdk augmenters: hand mirror and DemoGen-style trajectory augmentation, each checked by replay."""

from rwsdk_augment.check import AugmentationRejected, keep_replayable

__all__ = ["AugmentationRejected", "keep_replayable"]
