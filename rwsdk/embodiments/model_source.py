"""Resolving a model file inside the wheel that ships it, or inside the robot directory (no copies, no network).

A spec names a distribution (``wheel``) and a path relative to that distribution's install root
(for a normal wheel: site-packages), or, without ``wheel``, a path relative to its own robot directory (a model
shipped in the robot plugin itself, as ``rwsdk new embodiment`` writes it; it may not leave that directory,
symlinks resolved: the trust boundary of docs/add_your_robot.md). A wheel is found with ``importlib.metadata``:
in the environment first, then, for the wheels whose declared dependencies break rwsdk's (robosuite,
gymnasium-robotics), in the directory ``rwsdk models fetch`` unpacked them into
(:mod:`rwsdk.embodiments.model_cache`). The wheel is never imported (robosuite, for one, would pull its own
heavy dependencies at import).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

from rwsdk.embodiments.model_cache import FETCHED, cache_dir, cached_distribution
from rwsdk.embodiments.toml_table import Table, req, req_strs
from rwsdk.errors import FileFormatError, MissingModelWheelError

FORMATS = ("urdf", "mjcf")


@dataclass(frozen=True)
class ModelSource:
    """Where the model file comes from: a wheel and a path inside its install tree.

    Attributes:
        wheel: distribution name, e.g. ``"example-robot-data"``; ``""`` for a model inside the robot directory.
        path: file path relative to the distribution's install root (site-packages), or to ``root``.
        format: ``"urdf"`` or ``"mjcf"``.
        package_dirs: directories (relative to the same root) that resolve ``package://`` URIs.
        upstream: where the wheel's authors took the model from.
        licence: licence of the model files.
        rename_links: URDF links to rename (``old -> new``) where a link shares its name with a joint.
        root: the robot directory when the model ships inside it (no ``wheel``), else None.
    """

    wheel: str
    path: str
    format: str
    package_dirs: tuple[str, ...]
    upstream: str
    licence: str
    rename_links: dict[str, str] = field(default_factory=dict)
    root: Path | None = None

    @property
    def label(self) -> str:
        """``wheel:path``, or ``robot-dir:path`` for a model inside the robot directory (reports, reprs)."""
        return f"{self.wheel}:{self.path}" if self.root is None else f"{self.root.name}:{self.path}"


def read_toml(path: Path) -> dict[str, Any]:
    """Parse a TOML file, turning syntax errors into :class:`FileFormatError` with the line."""
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise FileFormatError(path, "file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise FileFormatError(path, f"invalid TOML: {exc}") from None


def check_inside(root: Path, rel: str, t: Table, key: str) -> None:
    """Refuse a robot-directory path that is absolute or leaves ``root`` (symlinks resolved)."""
    if Path(rel).is_absolute() or not (root / rel).resolve().is_relative_to(root.resolve()):
        raise FileFormatError(t.path, f"{t.key(key)} {rel!r} leaves the robot directory {root} (a spec reads only inside it)")


def parse_model_source(t: Table) -> ModelSource:
    """A robot spec's model table (``[model]``, a hand's ``[<side>.model]``): wheel (optional: without it the path is
    inside the robot directory), path, format, package_dirs, upstream, licence, rename_links."""
    fmt = req(t, "format", str)
    if fmt not in FORMATS:
        raise FileFormatError(t.path, f"{t.key('format')} must be one of {', '.join(FORMATS)}, got {fmt!r}")
    pkg = tuple(req_strs(t, "package_dirs")) if "package_dirs" in t.data else ()
    renames = t.data.get("rename_links", {})
    if not isinstance(renames, dict) or not all(isinstance(k, str) and isinstance(v, str) and v for k, v in renames.items()):
        raise FileFormatError(t.path, f"{t.key('rename_links')} must be a table of link name -> new name, got {renames!r}")
    if renames and fmt != "urdf":
        raise FileFormatError(t.path, f"{t.key('rename_links')} applies to URDF models only")
    path = req(t, "path", str)
    root = None
    if "wheel" not in t.data:
        root = t.path.parent
        for rel, key in [(path, "path"), *((d, "package_dirs") for d in pkg)]:
            check_inside(root, rel, t, key)
    src = ("" if root is not None else req(t, "wheel", str), path, fmt, pkg, req(t, "upstream", str), req(t, "licence", str))
    return ModelSource(*src, rename_links=dict(renames), root=root)


def models_extra() -> frozenset[str]:
    """The distributions of the ``rwsdk[models]`` extra, read from rwsdk's installed metadata."""
    try:
        lines = metadata.requires("rwsdk") or []
    except metadata.PackageNotFoundError:  # rwsdk run from a source tree that is not installed
        return frozenset()
    reqs = [Requirement(line) for line in lines]
    return frozenset(canonicalize_name(r.name) for r in reqs if r.marker is not None and r.marker.evaluate({"extra": "models"}))


def install_hint(wheel: str) -> str:
    """The command that makes model wheel ``wheel`` available (what really works for that wheel)."""
    fetched = FETCHED.get(wheel)
    if fetched is not None:
        where = f"the {wheel} {fetched.version} wheel unpacked into {cache_dir()} without its dependencies"
        return f"rwsdk models fetch {wheel} ({where}: {fetched.reason})"
    if canonicalize_name(wheel) in models_extra():
        return "pip install 'rwsdk[models]'"
    return f"pip install {wheel}"


def distribution(wheel: str) -> metadata.Distribution:
    """Distribution ``wheel``: installed in the environment, else fetched by ``rwsdk models fetch``.

    Raises:
        MissingModelWheelError: neither; the message names the command that provides it (:func:`install_hint`).
    """
    try:
        return metadata.distribution(wheel)
    except metadata.PackageNotFoundError as exc:
        dist = cached_distribution(wheel)
        if dist is not None:
            return dist
        raise MissingModelWheelError(wheel, install_hint(wheel)) from exc


def wheel_root(wheel: str) -> Path:
    """Install root of distribution ``wheel`` (the directory its RECORD paths are relative to).

    Raises:
        MissingDependencyError: the distribution is neither installed nor fetched; the message says how to get it.
    """
    return Path(str(distribution(wheel).locate_file("")))


def wheel_version(wheel: str) -> str:
    """Version of ``wheel`` (installed or fetched).

    Raises:
        MissingDependencyError: the distribution is neither installed nor fetched.
    """
    return distribution(wheel).version


def installed_version(source: ModelSource) -> str | None:
    """The version of the wheel shipping ``source``'s model; None when it ships in the robot directory or the wheel is
    neither installed nor fetched (an embodiment's ``info()`` lists the robot either way)."""
    if source.root is not None:
        return None
    try:
        return wheel_version(source.wheel)
    except MissingModelWheelError:
        return None


def model_root(source: ModelSource) -> Path:
    """The directory ``source``'s paths are relative to: its robot directory, else its wheel's install root.

    Raises:
        MissingDependencyError: the wheel is neither installed nor fetched.
    """
    return source.root if source.root is not None else wheel_root(source.wheel)


def resolve(source: ModelSource) -> tuple[Path, tuple[str, ...]]:
    """Absolute model path and ``package://`` search directories of ``source``.

    With ``source.rename_links`` the path is that of a renamed copy (see :mod:`rwsdk.embodiments.urdf_patch`).

    Raises:
        MissingDependencyError: the wheel is not installed.
        FileFormatError: the wheel is installed but does not ship the file (or the robot directory lacks it).
    """
    root = model_root(source)
    path = root / source.path
    if not path.is_file():
        where = (
            f"the robot directory {root}"
            if source.root is not None
            else f"the installed {source.wheel} {wheel_version(source.wheel)}"
        )
        raise FileFormatError(path, f"not shipped by {where}")
    if source.rename_links:
        from rwsdk.embodiments.urdf_patch import rename_links

        path = rename_links(path, source.rename_links)
    dirs = []
    for rel in source.package_dirs:
        d = root / rel
        if not d.is_dir():
            raise FileFormatError(d, f"package directory not shipped by {source.wheel or 'the robot directory'}")
        dirs.append(str(d))
    return path, tuple(dirs)
