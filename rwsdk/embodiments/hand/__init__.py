"""The generic dexterous-hand embodiment, declared by a ``spec.toml`` robot directory (kind ``hand``, both sides)."""

from rwsdk.embodiments.hand.embodiment import HandEmbodiment, KeypointSolve
from rwsdk.embodiments.hand.spec import HandSpec, SideSpec

__all__ = ["HandEmbodiment", "HandSpec", "KeypointSolve", "SideSpec"]
