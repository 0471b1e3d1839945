"""rwsdk-arms: first-party arm + parallel-gripper embodiments for rwsdk.

Each robot is a directory ``robots/<id>/`` (``spec.toml``, ``README.md``, ``LICENSE``); its model file
stays in the wheel that ships it. The entry point ``<id> = "rwsdk_arms:<id>"`` names a zero-argument
factory that this module makes on demand from the directory name, so adding a robot is adding a
directory (plus its entry-point line), never editing code.

    import rwsdk
    arm = rwsdk.get_plugin("embodiment", "panda")
    traj = arm.retarget_actions(grasp)            # GraspAction in the canonical frame
"""

from __future__ import annotations

from collections.abc import Callable
from importlib.resources import files
from pathlib import Path

from rwsdk.embodiments.arm.embodiment import ArmEmbodiment
from rwsdk.embodiments.arm.gripper import GripperSpec
from rwsdk.embodiments.arm.spec import ArmSpec, load_spec

__all__ = ["ArmEmbodiment", "ArmSpec", "GripperSpec", "load_embodiment", "load_spec", "robot_ids", "robots_dir"]


def robots_dir() -> Path:
    """The directory holding one sub-directory per robot."""
    return Path(str(files("rwsdk_arms") / "robots"))


def robot_ids() -> list[str]:
    """Ids of the robot directories shipped with this distribution (those holding a spec.toml)."""
    return sorted(p.name for p in robots_dir().iterdir() if (p / "spec.toml").is_file())


def load_embodiment(robot_id: str) -> ArmEmbodiment:
    """The embodiment of robot directory ``robot_id``.

    Raises:
        PluginNotFoundError: no such robot directory.
    """
    if robot_id not in robot_ids():
        from rwsdk.errors import PluginNotFoundError

        raise PluginNotFoundError("embodiment", robot_id, robot_ids())
    return ArmEmbodiment.from_directory(robots_dir() / robot_id)


def __getattr__(name: str) -> Callable[[], ArmEmbodiment]:
    """``rwsdk_arms.<id>``: the zero-argument factory of robot directory ``<id>`` (entry-point target)."""
    if name.startswith("_") or not (robots_dir() / name / "spec.toml").is_file():
        raise AttributeError(f"module 'rwsdk_arms' has no attribute {name!r} (robots: {', '.join(robot_ids())})")

    def factory() -> ArmEmbodiment:
        return load_embodiment(name)

    factory.__name__ = factory.__qualname__ = name
    factory.__doc__ = f"The {name} embodiment (rwsdk_arms/robots/{name}/spec.toml)."
    return factory
