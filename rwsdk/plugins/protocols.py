"""The small protocols every plugin kind implements.

An entry point in group ``rwsdk.<kind>s`` names a zero-argument callable (a class or a factory)
that returns the plugin object. The object must have a ``name`` equal to the entry-point name and
the methods listed in :data:`REQUIRED_METHODS` for its kind; the registry checks both at load.

Optional abilities are declared, never probed: a plugin lists them in a ``capabilities`` class attribute
(a ``frozenset[str]`` of names from :data:`CAPABILITIES` for its kind; an embodiment reports them in
``info()["capabilities"]`` too). The registry verifies at load that each declared capability has its
members, and callers ask :func:`rwsdk.plugins.has_capability` instead of looking for a method.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from rwsdk.core.demo import HOIDemo
from rwsdk.core.trajectory import RobotTrajectory

if TYPE_CHECKING:
    from rwsdk.actions import CanonicalActions

KINDS = ("embodiment", "estimator", "simulator", "reader", "exporter", "augmenter", "command")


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
    """A robot: its model, metadata and retargeting from canonical actions to joints.

    Optional abilities, declared in ``capabilities`` (and listed, sorted, in ``info()["capabilities"]``):

    - ``kinematics``: ``model`` is one :class:`rwsdk.kinematics.RobotModel` (a single TCP chain: FK, Jacobian).
    - ``model_file``: that model was built from a model file (``source_path``, ``source_format``), so a
      simulator can load the file and the conformance suite can compare the two.
    - ``ik``: ``retarget_actions(grasp)`` solves a :class:`rwsdk.core.grasp.GraspAction` by IK.
    - ``frame_kinematics``: ``conformance_kinematics()`` returns a
      :class:`rwsdk.conformance.frames.FrameRetargeting` (hands, humanoids: kinematics of named frames; a
      ``kinematics`` embodiment's RobotModel implements the same protocol's kinematics).
    - ``joint_limits``: ``joint_limits()`` returns (lower, upper) (n,) of the first trajectory columns.
    - ``posed_model``: ``posed_model(trajectory)`` returns its model file, root poses, joints and link
      positions by its own FK, for a kinematic replay in a free-root scene.
    - ``retime``: ``retarget(..., retime=True)`` slows the demo down where the joint velocity limits bind
      (``trajectory.metadata["source_time"]`` maps each frame back to the demo's clock; ``rwsdk replay`` and
      ``rwsdk run`` ask for it from the embodiments that declare it).
    """

    name: str
    capabilities: frozenset[str]

    def info(self) -> dict[str, Any]: ...

    def retarget(self, demo: HOIDemo, **options: Any) -> RobotTrajectory: ...


@runtime_checkable
class Estimator(Protocol):
    """Turns raw input or a demo into canonical parts (grasp actions, tracks, ...).

    Optional abilities (``capabilities``): ``demo_input`` (``estimate(demo)`` takes an :class:`HOIDemo`),
    ``sample_input`` (``estimate(source)`` takes a recording, a video or a file, and returns an
    :class:`HOIDemo`), ``batch`` (``estimate_batch(inputs)`` = ``[estimate(x) for x in inputs]``).
    """

    name: str

    def estimate(self, demo: HOIDemo, **options: Any) -> Any: ...


@runtime_checkable
class Simulator(Protocol):
    """Replays a trajectory with an embodiment and the demo's objects and reports the outcome.

    Optional abilities (``capabilities``): ``state`` (``get_state()`` / ``set_state(state)``), ``fk``
    (``tcp_pose(embodiment, q)``), ``render`` (``render(embodiment, trajectory, demo, out, **options)``
    writes a video and returns ``(path, report)``).
    """

    name: str

    def replay(self, embodiment: Embodiment, trajectory: RobotTrajectory, demo: HOIDemo | None = None, **options: Any) -> Any: ...


@runtime_checkable
class Exporter(Protocol):
    """Writes episodes to a training-data format."""

    name: str

    def export(self, episodes: Any, out: Path, **options: Any) -> Path: ...


@runtime_checkable
class Augmenter(Protocol):
    """Makes new demos or trajectories from old ones.

    Optional declaration: a class attribute ``embodiment_kinds`` (frozenset of ``info()["kind"]`` values, e.g.
    ``{"arm"}`` for an augmenter that swaps the hand's side and drops the body) names the embodiment kinds its demos
    are meant for; ``rwsdk run`` skips it for other kinds and records why. Without it, every kind.

    ``demo`` is an :class:`~rwsdk.HOIDemo` or the :class:`~rwsdk.CanonicalActions` made from one
    (:func:`rwsdk.canonical_actions`); an augmenter that needs hold segments takes them from the canonical
    actions' grasp segments rather than inventing them, and raises a typed ``rwsdk.errors.RwsdkError`` naming the
    reason when a demo has none (rwsdk-augment's ``AugmentationRejected``).
    """

    name: str

    def augment(self, demo: HOIDemo | CanonicalActions, **options: Any) -> Any: ...


@runtime_checkable
class Command(Protocol):
    """A sub-command of the ``rwsdk`` command line contributed by a distribution (``rwsdk run``, ``rwsdk view``).

    ``help`` is the one line ``rwsdk --help`` shows; ``add_arguments`` fills the sub-command's parser;
    ``run`` gets the parsed arguments and returns the exit code. Errors are raised as ``rwsdk.errors``
    exceptions: the CLI prints them on one line (``rwsdk NAME: error: ...``) and exits 1.
    """

    name: str
    help: str

    def add_arguments(self, parser: argparse.ArgumentParser) -> None: ...

    def run(self, args: argparse.Namespace) -> int: ...


PROTOCOLS: dict[str, type] = {
    "embodiment": Embodiment,
    "estimator": Estimator,
    "simulator": Simulator,
    "reader": Reader,
    "exporter": Exporter,
    "augmenter": Augmenter,
    "command": Command,
}

REQUIRED_METHODS: dict[str, tuple[str, ...]] = {
    "embodiment": ("info", "retarget"),
    "estimator": ("estimate",),
    "simulator": ("replay",),
    "reader": ("sniff", "read", "describe"),
    "exporter": ("export",),
    "augmenter": ("augment",),
    "command": ("add_arguments", "run"),
}

REQUIRED_TEXT: dict[str, tuple[str, ...]] = {"command": ("help",)}
"""Attributes that must be non-empty strings, per kind (besides ``name``)."""

CAPABILITIES: dict[str, dict[str, tuple[str, ...]]] = {
    "embodiment": {
        "kinematics": ("model",),
        "model_file": ("model",),
        "ik": ("retarget_actions()",),
        "frame_kinematics": ("conformance_kinematics()",),
        "joint_limits": ("joint_limits()",),
        "posed_model": ("posed_model()",),
        "retime": ("retarget()",),
    },
    "estimator": {"demo_input": ("estimate()",), "sample_input": ("estimate()",), "batch": ("estimate_batch()",)},
    "simulator": {"state": ("get_state()", "set_state()"), "fk": ("tcp_pose()",), "render": ("render()",)},
    "reader": {},
    "exporter": {},
    "augmenter": {},
    "command": {},
}
"""Kind -> capability name -> the members it needs (``"x()"``: a method; ``"x"``: an attribute or property).

What each capability means is in the docstring of the kind's protocol above."""
