"""The generic arm + hand composite embodiment (kind ``arm+hand``), declared by a ``spec.toml`` robot directory."""

from rwsdk.embodiments.composite.embodiment import ArmHandEmbodiment
from rwsdk.embodiments.composite.spec import CompositeSpec

__all__ = ["ArmHandEmbodiment", "CompositeSpec"]
