"""Typed access to parsed TOML tables, with errors that name the file and the key."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import FileFormatError

_TYPE_NAMES = {str: "a string", int: "an integer", float: "a number", list: "an array", dict: "a table"}


@dataclass(frozen=True)
class Table:
    """One TOML table: its data, the file it came from and its dotted section name ('' = top)."""

    data: dict[str, Any]
    path: Path
    section: str

    def key(self, name: str) -> str:
        return f"[{self.section}].{name}" if self.section else name

    def sub(self, name: str) -> Table:
        """The sub-table ``name``; missing or not a table raises :class:`FileFormatError`."""
        value = self.data.get(name)
        dotted = f"{self.section}.{name}" if self.section else name
        if not isinstance(value, dict):
            what = "missing" if value is None else f"not a table ({type(value).__name__})"
            raise FileFormatError(self.path, f"table [{dotted}] is {what}")
        return Table(value, self.path, dotted)


def req(t: Table, name: str, typ: type) -> Any:
    """Required key of type ``typ`` (an int is accepted where a float is asked)."""
    if name not in t.data:
        raise FileFormatError(t.path, f"required key {t.key(name)} is missing")
    value = t.data[name]
    ok = isinstance(value, typ) and not isinstance(value, bool)
    if typ is float and isinstance(value, int) and not isinstance(value, bool):
        ok, value = True, float(value)
    if not ok:
        raise FileFormatError(t.path, f"{t.key(name)} must be {_TYPE_NAMES.get(typ, typ.__name__)}, got {value!r}")
    if typ is float and not math.isfinite(value):
        raise FileFormatError(t.path, f"{t.key(name)} must be finite, got {value!r}")
    return value


def req_strs(t: Table, name: str) -> list[str]:
    """Required non-empty array of strings."""
    value = req(t, name, list)
    if not value or not all(isinstance(v, str) and v for v in value):
        raise FileFormatError(t.path, f"{t.key(name)} must be a non-empty array of strings, got {value!r}")
    return list(value)


def req_floats(t: Table, name: str, n: int | None = None) -> list[float]:
    """Required array of finite numbers, of length ``n`` when given."""
    value = req(t, name, list)
    good = all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
    if not good or (n is not None and len(value) != n):
        want = f"{n} finite numbers" if n is not None else "finite numbers"
        raise FileFormatError(t.path, f"{t.key(name)} must be an array of {want}, got {value!r}")
    return [float(v) for v in value]


def rpy_matrix(rpy: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation R = Rz(yaw) Ry(pitch) Rx(roll) (URDF convention), ``rpy`` (3,) [rad]."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def pose_from(t: Table) -> NDArray[np.float64]:
    """A (4, 4) pose from ``xyz`` [m] + ``rpy`` [rad] (URDF order), or from a 4x4 ``matrix``."""
    if "matrix" in t.data:
        if "xyz" in t.data or "rpy" in t.data:
            raise FileFormatError(t.path, f"[{t.section}] gives both matrix and xyz/rpy; give one")
        rows = req(t, "matrix", list)
        try:
            T = np.array(rows, dtype=float)
        except (TypeError, ValueError):
            raise FileFormatError(t.path, f"{t.key('matrix')} must be a 4x4 array of numbers") from None
        if T.shape != (4, 4) or not np.isfinite(T).all():
            raise FileFormatError(t.path, f"{t.key('matrix')} must be a finite 4x4 array, got shape {T.shape}")
        R = T[:3, :3]
        if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0 or not np.allclose(T[3], [0, 0, 0, 1]):
            raise FileFormatError(t.path, f"{t.key('matrix')} is not a rigid transform (proper rotation, last row 0 0 0 1)")
        return T
    T = np.eye(4)
    T[:3, 3] = req_floats(t, "xyz", 3)
    T[:3, :3] = rpy_matrix(np.array(req_floats(t, "rpy", 3)))
    return T
