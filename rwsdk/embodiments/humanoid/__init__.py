"""The generic floating-base humanoid embodiment, declared by a ``spec.toml`` robot directory (kind ``humanoid``)."""

from rwsdk.embodiments.humanoid.embodiment import HumanoidEmbodiment
from rwsdk.embodiments.humanoid.spec import HumanoidSpec

__all__ = ["HumanoidEmbodiment", "HumanoidSpec"]
