"""The generic arm + parallel-gripper embodiment, declared by a ``spec.toml`` robot directory."""

from rwsdk.embodiments.arm.embodiment import ArmEmbodiment
from rwsdk.embodiments.arm.gripper import GripperSpec
from rwsdk.embodiments.arm.retime import RetimeOptions
from rwsdk.embodiments.arm.spec import ArmSpec

__all__ = ["ArmEmbodiment", "ArmSpec", "GripperSpec", "RetimeOptions"]
