"""A robot directory: ``spec.toml`` + ``README.md`` + ``LICENSE``, the unit every embodiment plugin ships."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from rwsdk.embodiments.model_source import read_toml
from rwsdk.embodiments.toml_table import Table, req
from rwsdk.errors import FileFormatError

REQUIRED_FILES = ("spec.toml", "README.md", "LICENSE")


def open_robot_directory(directory: Path, kind: str, required_files: Sequence[str] = REQUIRED_FILES) -> Table:
    """The top table of ``directory/spec.toml`` after the checks every robot directory shares.

    Raises:
        FileFormatError: a required file is missing, the TOML is invalid, ``id`` differs from the
            directory name, or ``kind`` is not ``kind``.
    """
    directory = Path(directory)
    for name in required_files:
        if not (directory / name).is_file():
            raise FileFormatError(directory / name, "required file of a robot directory is missing")
    path = directory / "spec.toml"
    top = Table(read_toml(path), path, "")
    rid = req(top, "id", str)
    if rid != directory.name:
        raise FileFormatError(path, f"id {rid!r} must equal the directory name {directory.name!r}")
    got = req(top, "kind", str)
    if got != kind:
        raise FileFormatError(path, f"kind must be {kind!r} for this embodiment, got {got!r}")
    return top


def retarget_weights(t: Table, allowed: Sequence[str] | None = None) -> dict[str, float]:
    """The ``[retarget]`` table: finite numbers >= 0 (keys limited to ``allowed`` when given)."""
    out: dict[str, float] = {}
    for key, value in t.data.items():
        if allowed is not None and key not in allowed:
            raise FileFormatError(t.path, f"[retarget].{key}: unknown key (expected one of {', '.join(allowed)})")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
            raise FileFormatError(t.path, f"[retarget].{key} must be a finite number >= 0, got {value!r}")
        out[key] = float(value)
    return out
