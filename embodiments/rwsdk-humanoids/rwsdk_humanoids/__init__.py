"""rwsdk-humanoids: first-party floating-base humanoid embodiments for rwsdk (G1, H1, Talos).

Each robot is a directory ``robots/<id>/`` (``spec.toml``, ``README.md``, ``LICENSE``); its model file
stays in the wheel that ships it. The entry point ``<id> = "rwsdk_humanoids:<id>"`` names a zero-argument
factory that this module makes on demand from the directory name, so adding a robot is adding a
directory (plus its entry-point line), never editing code.

    import rwsdk
    g1 = rwsdk.get_embodiment("g1")
    traj = g1.retarget(canonical_demo)            # a demo with a BodyTrack, in the canonical frame
"""

from __future__ import annotations

from collections.abc import Callable
from importlib.resources import files
from pathlib import Path

from rwsdk_humanoids.embodiment import HumanoidEmbodiment
from rwsdk_humanoids.spec import HumanoidSpec, load_spec

__all__ = ["HumanoidEmbodiment", "HumanoidSpec", "load_embodiment", "load_spec", "robot_ids", "robots_dir"]


def robots_dir() -> Path:
    """The directory holding one sub-directory per robot."""
    return Path(str(files("rwsdk_humanoids") / "robots"))


def robot_ids() -> list[str]:
    """Ids of the robot directories shipped with this distribution (those holding a spec.toml)."""
    return sorted(p.name for p in robots_dir().iterdir() if (p / "spec.toml").is_file())


def load_embodiment(robot_id: str) -> HumanoidEmbodiment:
    """The embodiment of robot directory ``robot_id``.

    Raises:
        PluginNotFoundError: no such robot directory.
    """
    if robot_id not in robot_ids():
        from rwsdk.errors import PluginNotFoundError

        raise PluginNotFoundError("embodiment", robot_id, robot_ids())
    return HumanoidEmbodiment.from_directory(robots_dir() / robot_id)


def __getattr__(name: str) -> Callable[[], HumanoidEmbodiment]:
    """``rwsdk_humanoids.<id>``: the zero-argument factory of robot directory ``<id>`` (entry-point target)."""
    if name.startswith("_") or not (robots_dir() / name / "spec.toml").is_file():
        raise AttributeError(f"module 'rwsdk_humanoids' has no attribute {name!r} (robots: {', '.join(robot_ids())})")

    def factory() -> HumanoidEmbodiment:
        return load_embodiment(name)

    factory.__name__ = factory.__qualname__ = name
    factory.__doc__ = f"The {name} embodiment (rwsdk_humanoids/robots/{name}/spec.toml)."
    return factory
