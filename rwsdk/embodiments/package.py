"""An embodiment distribution as data: ``<package>/robots/<id>/`` directories and entry points, no code.

A first-party or third-party distribution's ``__init__.py`` is three lines::

    from rwsdk.embodiments.package import RobotPackage

    _robots = RobotPackage(__name__)
    __getattr__, load_embodiment, robot_ids, robots_dir, embodiment_names = _robots.exports()

and its ``pyproject.toml`` lists one entry point per embodiment: ``panda = "mybots:panda"`` for arms and
humanoids (one embodiment per directory), ``allegro-right = "mybots:allegro_right"`` for each side a hand or
an arm + hand composite declares (``<id>_<side>``). The generic embodiment of the spec's ``kind``
(:mod:`rwsdk.embodiments.arm`, ``.hand``, ``.humanoid``, ``.composite``) does the work.

A spec names another robot directory (a composite's arm and hand, a humanoid's hands) by a *robot reference*
``"<package>:<id>"`` (:mod:`rwsdk.embodiments.reference`): directory ``<id>`` of the installed package
``<package>``'s ``robots/``. The distribution holding the reference declares the one it names as a dependency.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from rwsdk.embodiments.reference import package_robots_dir
from rwsdk.errors import FileFormatError, PluginNotFoundError

SIDES = ("left", "right")


def load_directory(directory: Path, side: str | None = None) -> Any:
    """The generic embodiment of a robot directory (its spec's kind decides which); ``side`` for hands and composites."""
    from rwsdk.embodiments.spec import load_spec

    spec = load_spec(directory)
    if spec.kind in ("hand", "arm+hand") and side is None:
        raise FileFormatError(spec.spec_path, f"a {spec.kind} embodiment needs a side ({', '.join(sorted(spec.sides))})")
    if spec.kind == "arm":
        from rwsdk.embodiments.arm import ArmEmbodiment

        return ArmEmbodiment(spec)
    if spec.kind == "humanoid":
        from rwsdk.embodiments.humanoid import HumanoidEmbodiment

        return HumanoidEmbodiment(spec)
    if spec.kind == "hand":
        from rwsdk.embodiments.hand import HandEmbodiment

        return HandEmbodiment(spec, side)
    from rwsdk.embodiments.composite import ArmHandEmbodiment

    return ArmHandEmbodiment(spec, side)


class RobotPackage:
    """The robot directories of one installed package and the entry-point factories made from them."""

    def __init__(self, package: str):
        self.package = package

    def robots_dir(self) -> Path:
        """The directory holding one sub-directory per robot."""
        return package_robots_dir(self.package)

    def robot_ids(self) -> list[str]:
        """Ids of the robot directories shipped (those holding a spec.toml)."""
        return sorted(p.name for p in self.robots_dir().iterdir() if (p / "spec.toml").is_file())

    def _sides(self, rid: str) -> tuple[str, ...] | None:
        """The sides a sided spec (hand, composite) declares; None for a one-embodiment directory."""
        from rwsdk.embodiments.spec import load_spec

        spec = load_spec(self.robots_dir() / rid)
        return tuple(spec.sides) if spec.kind in ("hand", "arm+hand") else None

    def embodiment_names(self) -> list[str]:
        """Every embodiment name the shipped specs give: ``<id>`` or ``<id>-<side>`` (``_`` in ids shown as ``-``)."""
        out = []
        for rid in self.robot_ids():
            sides = self._sides(rid)
            out += [rid] if sides is None else [f"{rid.replace('_', '-')}-{s}" for s in sides]
        return sorted(out)

    def _split(self, name: str) -> tuple[str, str | None] | None:
        """(robot id, side) of an embodiment or attribute name, or None when nothing shipped has it."""
        ids = self.robot_ids()
        if name in ids and self._sides(name) is None:
            return name, None
        head, sep, side = name.replace("-", "_").rpartition("_")
        rid = next((i for i in ids if i.replace("-", "_") == head), None)
        if sep and side in SIDES and rid is not None:
            sides = self._sides(rid)
            if sides is not None and side in sides:
                return rid, side
        return None

    def load_embodiment(self, name: str) -> Any:
        """The embodiment ``name`` (``<id>`` or ``<id>-<side>``; ``_`` accepted for ``-``).

        Raises:
            PluginNotFoundError: no such robot directory or side.
        """
        found = self._split(name)
        if found is None:
            raise PluginNotFoundError("embodiment", name, self.embodiment_names())
        return load_directory(self.robots_dir() / found[0], found[1])

    def factory(self, name: str) -> Callable[[], Any]:
        """``<package>.<attr>``: the zero-argument factory of embodiment ``attr`` (the entry-point target)."""
        if name.startswith("_"):  # introspection (__wrapped__, _pytest...) is no robot: answer without reading specs
            raise AttributeError(f"module {self.package!r} has no attribute {name!r}")
        found = self._split(name)
        if found is None:
            raise AttributeError(
                f"module {self.package!r} has no attribute {name!r} (robots: {', '.join(self.embodiment_names())})"
            )
        rid, side = found

        def make() -> Any:
            return load_directory(self.robots_dir() / rid, side)

        make.__name__ = make.__qualname__ = name
        make.__doc__ = f"The {name} embodiment ({self.package}/robots/{rid}/spec.toml{'' if side is None else ', side ' + side})."
        return make

    def exports(self) -> tuple[Callable[..., Any], ...]:
        """(``__getattr__``, ``load_embodiment``, ``robot_ids``, ``robots_dir``, ``embodiment_names``) for the package module."""
        return self.factory, self.load_embodiment, self.robot_ids, self.robots_dir, self.embodiment_names
