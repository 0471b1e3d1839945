"""Locating robot model files shipped by installed wheels (no copies, no network).

``example-robot-data`` installs in the cmeel layout: its files live under
``<site-packages>/cmeel.prefix/share/example-robot-data/robots``. The directory is found through
the distribution's own file list (``importlib.metadata``), so it works for any install prefix.
"""

from __future__ import annotations

import functools
from pathlib import Path

from rwsdk.errors import FileFormatError, MissingDependencyError

_MARKER = "share/example-robot-data/robots/"


@functools.cache
def example_robot_data_dir() -> Path:
    """The ``robots`` directory of the installed ``example-robot-data`` wheel.

    Raises:
        MissingDependencyError: the distribution is not installed (extra ``robotics``).
        FileFormatError: it is installed but ships no ``robots`` directory.
    """
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError as exc:
        raise MissingDependencyError(module="example-robot-data", extra="robotics") from exc
    for f in dist.files or ():
        posix = f.as_posix()
        i = posix.find(_MARKER)
        if i >= 0:
            root = Path(str(dist.locate_file(posix[: i + len(_MARKER)])))
            if root.is_dir():
                return root
    raise FileFormatError(dist.locate_file(""), "example-robot-data is installed but has no share/example-robot-data/robots")


def example_robot_data_package_dir() -> Path:
    """The ``share`` directory that resolves ``package://example-robot-data/...`` mesh URIs."""
    return example_robot_data_dir().parent.parent


def example_robot(relative: str) -> Path:
    """A file inside example-robot-data's ``robots`` directory, e.g. ``"panda_description/urdf/panda.urdf"``.

    Raises:
        FileFormatError: the file does not exist in the installed version.
    """
    path = example_robot_data_dir() / relative
    if not path.is_file():
        raise FileFormatError(path, "not shipped by the installed example-robot-data")
    return path
