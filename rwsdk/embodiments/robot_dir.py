"""A robot directory: ``spec.toml`` + ``README.md`` + ``LICENSE``, the unit every embodiment plugin ships."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rwsdk.embodiments.model_source import read_toml
from rwsdk.embodiments.toml_table import Table, req, req_strs
from rwsdk.errors import FileFormatError

REQUIRED_FILES = ("spec.toml", "README.md", "LICENSE")
PLACEHOLDER = "TODO: fill in"  # what `rwsdk new embodiment` writes where it knows no value (licence, upstream, a link)


@dataclass(frozen=True)
class RobotHeader:
    """The keys every spec shares, whatever its kind: ``id`` (= the directory name), ``kind``, ``name``,
    ``maker``, ``licence`` (of the model) and ``tags``."""

    directory: Path
    id: str
    kind: str
    name: str
    maker: str
    licence: str
    tags: tuple[str, ...]

    def fields(self) -> dict[str, Any]:
        """The shared keys every kind's spec dataclass carries (``directory``, ``id``, ``name``, ``maker``,
        ``licence``, ``tags``): ``KindSpec(**header.fields(), ...kind tables...)``."""
        return {k: getattr(self, k) for k in ("directory", "id", "name", "maker", "licence", "tags")}


def open_robot_directory(directory: Path, required_files: Sequence[str] = REQUIRED_FILES) -> tuple[Table, RobotHeader]:
    """The top table of ``directory/spec.toml`` and its shared keys, after the checks every robot directory shares.

    Raises:
        FileFormatError: a required file is missing, the TOML is invalid, ``id`` differs from the
            directory name, or a shared key is missing or mistyped.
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
    header = RobotHeader(
        directory, rid, req(top, "kind", str), req(top, "name", str), req(top, "maker", str), req(top, "licence", str),
        tuple(req_strs(top, "tags")),
    )  # fmt: skip
    return top, header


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


class RobotDirectoryEmbodiment:
    """What every generic embodiment reads from its robot directory beyond its kind's tables (``self.spec``)."""

    spec: Any

    @property
    def conformance(self) -> dict[str, Any]:
        """The spec's optional ``[conformance]`` table (expected failures, samples, budgets; see docs/conformance.md),
        read by :mod:`rwsdk.conformance` (``{}`` without one)."""
        raw = read_toml(self.spec.spec_path).get("conformance", {})
        if not isinstance(raw, dict):
            raise FileFormatError(self.spec.spec_path, f"[conformance] must be a table, got {raw!r}")
        return dict(raw)
