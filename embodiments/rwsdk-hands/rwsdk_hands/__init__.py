"""rwsdk-hands: first-party dexterous-hand embodiments for rwsdk.

Each hand is a directory ``robots/<id>/`` (``spec.toml``, ``README.md``, ``LICENSE``) serving both
sides; its model files stay in the wheels that ship them. The entry point
``<id>-<side> = "rwsdk_hands:<id>_<side>"`` names a zero-argument factory made here on demand from the
directory name and the side, so adding a hand is adding a directory (plus its entry-point lines).

    import rwsdk
    hand = rwsdk.get_plugin("embodiment", "allegro-right")
    traj = hand.retarget(demo, hand="right", objective="vector")
"""

from __future__ import annotations

from collections.abc import Callable
from importlib.resources import files
from pathlib import Path
from typing import Any

from rwsdk_hands.embodiment import HandEmbodiment
from rwsdk_hands.spec import HandSpec, load_spec

__all__ = [
    "HandEmbodiment",
    "HandSpec",
    "composites_dir",
    "embodiment_names",
    "load_embodiment",
    "load_spec",
    "robot_ids",
    "robots_dir",
]


def robots_dir() -> Path:
    """The directory holding one sub-directory per hand."""
    return Path(str(files("rwsdk_hands") / "robots"))


def robot_ids() -> list[str]:
    """Ids of the hand directories shipped with this distribution (those holding a spec.toml)."""
    return sorted(p.name for p in robots_dir().iterdir() if (p / "spec.toml").is_file())


def embodiment_names() -> list[str]:
    """Every ``<id>-<side>`` the shipped specs declare."""
    return sorted(f"{rid}-{side}" for rid in robot_ids() for side in load_spec(robots_dir() / rid).sides)


def load_embodiment(name: str) -> HandEmbodiment:
    """The embodiment ``<id>-<side>`` (``_`` accepted for ``-``).

    Raises:
        PluginNotFoundError: no such hand directory or side.
    """
    rid, _, side = name.replace("_", "-").rpartition("-")
    if rid not in robot_ids() or side not in load_spec(robots_dir() / rid).sides:
        from rwsdk.errors import PluginNotFoundError

        raise PluginNotFoundError("embodiment", name, embodiment_names())
    return HandEmbodiment.from_directory(robots_dir() / rid, side)


def composites_dir() -> Path:
    """The directory holding one sub-directory per arm + hand composite."""
    return Path(str(files("rwsdk_hands") / "composites"))


def __getattr__(name: str) -> Callable[[], Any]:
    """``rwsdk_hands.<id>_<side>``: the zero-argument factory of that hand side or composite (entry-point target)."""
    rid, _, side = name.rpartition("_")
    if not name.startswith("_") and side in ("left", "right") and (composites_dir() / rid / "spec.toml").is_file():

        def composite() -> Any:
            from rwsdk_hands.composite import ArmHandEmbodiment

            return ArmHandEmbodiment(composites_dir() / rid, side)

        composite.__name__ = composite.__qualname__ = name
        return composite
    if name.startswith("_") or side not in ("left", "right") or not (robots_dir() / rid / "spec.toml").is_file():
        raise AttributeError(f"module 'rwsdk_hands' has no attribute {name!r} (hands: {', '.join(embodiment_names())})")

    def factory() -> HandEmbodiment:
        return load_embodiment(f"{rid}-{side}")

    factory.__name__ = factory.__qualname__ = name
    factory.__doc__ = f"The {rid}-{side} embodiment (rwsdk_hands/robots/{rid}/spec.toml, side {side})."
    return factory
