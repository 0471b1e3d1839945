"""The small protocols every plugin kind implements.

An entry point in group ``rwsdk.<kind>s`` names a zero-argument callable (a class or a factory)
that returns the plugin object. The object must have a ``name`` equal to the entry-point name and
the methods listed in :data:`REQUIRED_METHODS` for its kind; the registry checks both at load.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from rwsdk.core.demo import HOIDemo
from rwsdk.core.trajectory import RobotTrajectory

KINDS = ("embodiment", "estimator", "simulator", "reader", "exporter", "augmenter")


def group_of(kind: str) -> str:
    """Entry-point group of a plugin kind: ``reader`` -> ``rwsdk.readers``."""
    return f"rwsdk.{kind}s"


@runtime_checkable
class Reader(Protocol):
    """Reads one dataset format into an :class:`HOIDemo`.

    ``sniff`` is cheap (file names, a header line) and never raises for a foreign input; ``read``
    validates everything and raises :class:`rwsdk.errors.FileFormatError` for malformed input.
    ``describe`` says which quaternion order and frame the reader reads and what it converts.
    """

    name: str

    def sniff(self, path: Path) -> bool: ...

    def read(self, path: Path, **options: Any) -> HOIDemo: ...

    def describe(self) -> dict[str, str]: ...


@runtime_checkable
class Embodiment(Protocol):
    """A robot: its model, metadata and retargeting from canonical actions to joints."""

    name: str

    def info(self) -> dict[str, Any]: ...

    def retarget(self, demo: HOIDemo, **options: Any) -> RobotTrajectory: ...


@runtime_checkable
class Estimator(Protocol):
    """Turns raw input or a demo into canonical parts (grasp actions, tracks, ...)."""

    name: str

    def estimate(self, demo: HOIDemo, **options: Any) -> Any: ...


@runtime_checkable
class Simulator(Protocol):
    """Replays a trajectory with an embodiment and the demo's objects and reports the outcome."""

    name: str

    def replay(self, embodiment: Embodiment, trajectory: RobotTrajectory, demo: HOIDemo | None = None, **options: Any) -> Any: ...


@runtime_checkable
class Exporter(Protocol):
    """Writes episodes to a training-data format."""

    name: str

    def export(self, episodes: Any, out: Path, **options: Any) -> Path: ...


@runtime_checkable
class Augmenter(Protocol):
    """Makes new demos or trajectories from old ones."""

    name: str

    def augment(self, demo: HOIDemo, **options: Any) -> Any: ...


PROTOCOLS: dict[str, type] = {
    "embodiment": Embodiment,
    "estimator": Estimator,
    "simulator": Simulator,
    "reader": Reader,
    "exporter": Exporter,
    "augmenter": Augmenter,
}

REQUIRED_METHODS: dict[str, tuple[str, ...]] = {
    "embodiment": ("info", "retarget"),
    "estimator": ("estimate",),
    "simulator": ("replay",),
    "reader": ("sniff", "read", "describe"),
    "exporter": ("export",),
    "augmenter": ("augment",),
}
