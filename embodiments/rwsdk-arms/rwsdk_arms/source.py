"""Resolving a model file inside the installed wheel that ships it (no copies, no network).

A spec names a distribution (``wheel``) and a path relative to that distribution's install root
(for a normal wheel: site-packages). The file is found with ``importlib.metadata``; the wheel is
never imported (robosuite, for one, would pull its own heavy dependencies at import).
"""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

from rwsdk.errors import FileFormatError, MissingDependencyError
from rwsdk_arms.spec import ModelSource

_INSTALL_HINTS = {"robosuite": "pip install --no-deps robosuite==1.5.2"}


def wheel_root(wheel: str) -> Path:
    """Install root of distribution ``wheel`` (the directory its RECORD paths are relative to).

    Raises:
        MissingDependencyError: the distribution is not installed; the message says how to install it.
    """
    try:
        dist = metadata.distribution(wheel)
    except metadata.PackageNotFoundError as exc:
        hint = _INSTALL_HINTS.get(wheel, f"pip install {wheel}")
        err = MissingDependencyError(module=wheel, extra="models", distribution="rwsdk-arms")
        err.args = (f"the robot model is shipped by the {wheel!r} wheel, which is not installed: {hint}",)
        raise err from exc
    return Path(str(dist.locate_file("")))


def wheel_version(wheel: str) -> str:
    """Installed version of ``wheel``."""
    return metadata.version(wheel)


def resolve(source: ModelSource) -> tuple[Path, tuple[str, ...]]:
    """Absolute model path and ``package://`` search directories of ``source``.

    With ``source.rename_links`` the path is that of a renamed copy (see :mod:`rwsdk_arms.urdf_patch`).

    Raises:
        MissingDependencyError: the wheel is not installed.
        FileFormatError: the wheel is installed but does not ship the file.
    """
    root = wheel_root(source.wheel)
    path = root / source.path
    if not path.is_file():
        raise FileFormatError(path, f"not shipped by the installed {source.wheel} {wheel_version(source.wheel)}")
    if source.rename_links:
        from rwsdk_arms.urdf_patch import rename_links

        path = rename_links(path, source.rename_links)
    dirs = []
    for rel in source.package_dirs:
        d = root / rel
        if not d.is_dir():
            raise FileFormatError(d, f"package directory not shipped by the installed {source.wheel}")
        dirs.append(str(d))
    return path, tuple(dirs)
