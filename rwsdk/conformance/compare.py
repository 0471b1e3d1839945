"""Field-by-field comparison of core objects (demos, tracks, trajectories) for round-trip checks."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path
from typing import Any

import numpy as np

TIMING = re.compile(r"(^|_)(wall|seconds|elapsed|ms|ms_per_frame|s_per_frame|duration_s|timing)($|_)")
"""Field / key names holding measured run time, which no determinism check compares (``wall_seconds``, ``ms_per_frame``)."""


def differences(
    a: Any, b: Any, where: str = "", skip: tuple[str, ...] = (), limit: int = 20, ignore_timing: bool = False
) -> list[str]:
    """Human-readable differences between ``a`` and ``b`` (empty when equal; NaN equals NaN, exact values).

    ``skip``: dataclass field names not compared; ``ignore_timing``: also skip fields / keys matching :data:`TIMING`.
    """
    out: list[str] = []
    _diff(a, b, where or type(a).__name__, (skip, ignore_timing), out)
    return out[:limit]


def _skipped(name: str, skip: tuple[tuple[str, ...], bool]) -> bool:
    return name in skip[0] or (skip[1] and bool(TIMING.search(name)))


def _diff(a: Any, b: Any, where: str, skip: tuple[tuple[str, ...], bool], out: list[str]) -> None:
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        if type(a) is not type(b):
            out.append(f"{where}: type {type(a).__name__} became {type(b).__name__}")
            return
        for f in dataclasses.fields(a):
            if not _skipped(f.name, skip):
                _diff(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}", skip, out)
        return
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        x, y = np.asarray(a), np.asarray(b)
        if x.shape != y.shape:
            out.append(f"{where}: shape {x.shape} became {y.shape}")
        elif x.dtype.kind != y.dtype.kind:
            out.append(f"{where}: dtype {x.dtype} became {y.dtype}")
        elif x.dtype.kind in "fc":
            if not np.array_equal(x, y, equal_nan=True):
                bad = ~((x == y) | (np.isnan(x) & np.isnan(y)))
                out.append(f"{where}: {int(bad.sum())} values differ (first at index {np.argwhere(bad)[0].tolist()})")
        elif not np.array_equal(x, y):
            out.append(f"{where}: values differ")
        return
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        if len(a) != len(b):
            out.append(f"{where}: length {len(a)} became {len(b)}")
            return
        for i, (x, y) in enumerate(zip(a, b)):
            _diff(x, y, f"{where}[{i}]", skip, out)
        return
    if isinstance(a, dict) and isinstance(b, dict):
        if {k for k in a if not _skipped(str(k), skip)} != {k for k in b if not _skipped(str(k), skip)}:
            out.append(f"{where}: keys {sorted(map(str, set(a) ^ set(b)))} differ")
        for k in set(a) & set(b):
            if not _skipped(str(k), skip):
                _diff(a[k], b[k], f"{where}[{k!r}]", skip, out)
        return
    if isinstance(a, (str, Path, int, float, bool, type(None))) or isinstance(b, (str, Path, int, float, bool, type(None))):
        same = a == b or (isinstance(a, float) and isinstance(b, float) and np.isnan(a) and np.isnan(b))
        if isinstance(a, (str, Path)) and isinstance(b, (str, Path)):
            same = str(a) == str(b)
        if not same:
            out.append(f"{where}: {a!r} became {b!r}")
        return
    if type(a) is not type(b):  # meshes and other library objects: compare the kind only
        out.append(f"{where}: type {type(a).__name__} became {type(b).__name__}")
