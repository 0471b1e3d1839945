"""Robot references: ``"<package>:<id>"`` names directory ``<id>`` of an installed package's ``robots/``.

A spec names another robot directory (a composite's arm and hand, a humanoid's hands) by such a reference. The
referenced directory is read as data through :mod:`importlib.resources`, never by importing code from it. This
module sits below the spec loaders and the generic embodiments (it imports only :mod:`rwsdk.errors`), so the kind
specs can resolve references without importing :mod:`rwsdk.embodiments.package`, which imports them.
"""

from __future__ import annotations

import re
from importlib.resources import files
from pathlib import Path

from rwsdk.errors import FileFormatError

_REFERENCE = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*):([A-Za-z0-9][A-Za-z0-9_.-]*)$")


def package_robots_dir(package: str) -> Path:
    """``<package>/robots`` of an installed package (read as data)."""
    return Path(str(files(package) / "robots"))


def resolve_reference(reference: str, where: Path, key: str) -> Path:
    """The robot directory a reference ``"<package>:<id>"`` names.

    Raises:
        FileFormatError: (naming ``where`` and ``key``) the reference is malformed, its package is not installed, or
            it names no robot directory.
    """
    m = _REFERENCE.match(reference) if isinstance(reference, str) else None
    if m is None:
        raise FileFormatError(
            where, f'{key} must be a robot reference "<package>:<id>" (e.g. "rwsdk_arms:ur5e"), got {reference!r}'
        )
    package, rid = m.groups()
    try:
        directory = package_robots_dir(package) / rid
    except ModuleNotFoundError as exc:
        raise FileFormatError(
            where, f"{key} = {reference!r}: package {package!r} is not installed (pip install {package.replace('_', '-')})"
        ) from exc
    if not (directory / "spec.toml").is_file():
        raise FileFormatError(where, f"{key} = {reference!r}: package {package!r} has no robot directory {rid!r}")
    return directory
