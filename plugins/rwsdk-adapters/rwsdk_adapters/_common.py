"""Helpers shared by the adapters: options, frame rates and clocks (:func:`rwsdk.core.clock.check_clock`), rotations
read from text."""

from __future__ import annotations

import numbers
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import ROTATION_TOL
from rwsdk.core.clock import MAX_RATE_HZ, check_clock
from rwsdk.errors import FileFormatError, ValidationError

REPAIR_TOL = 1e-3
"""Rotations printed with few digits deviate from orthonormal; up to this much they are projected
onto SO(3) (and the provenance says so), beyond it they are an error."""


def check_options(reader: str, options: dict[str, Any], allowed: Iterable[str]) -> None:
    """ValidationError naming any option the reader does not know."""
    allowed = tuple(allowed)
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise ValidationError(f"{reader} reader options", "only " + (", ".join(allowed) or "no options"), f"unknown {unknown}")


def check_fps(reader: str, fps: Any) -> float:
    """The ``fps`` option [Hz]: a number in (0, :data:`rwsdk.core.clock.MAX_RATE_HZ`], or a ValidationError."""
    if isinstance(fps, bool) or not (isinstance(fps, numbers.Real) and np.isfinite(fps) and 0 < fps <= MAX_RATE_HZ):
        raise ValidationError(f"{reader} reader option fps", f"a frame rate in (0, {MAX_RATE_HZ:g}] [Hz]", repr(fps))
    return float(fps)


def check_positive(field: str, value: Any) -> float:
    """A finite number > 0, or a ValidationError naming ``field``."""
    if isinstance(value, bool) or not (isinstance(value, numbers.Real) and np.isfinite(value) and value > 0):
        raise ValidationError(field, "a finite number > 0", repr(value))
    return float(value)


def proper_rotation(R: NDArray[np.float64], path: Path, where: str) -> tuple[NDArray[np.float64], float]:
    """(the nearest rotation, deviation of R from it); FileFormatError when R is no rotation.

    Deviation is max |R^T R - I| and |det R - 1|. Below ``ROTATION_TOL`` R is returned as is.
    """
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3) or not np.isfinite(R).all():
        raise FileFormatError(path, f"{where}: expected a finite 3x3 rotation, got {R.tolist()}")
    dev = max(float(np.abs(R.T @ R - np.eye(3)).max()), abs(float(np.linalg.det(R)) - 1.0))
    if dev <= ROTATION_TOL:
        return R, dev
    if dev > REPAIR_TOL:
        raise FileFormatError(path, f"{where}: not a rotation (|R^T R - I|, |det R - 1| up to {dev:.3g})")
    U, _, Vt = np.linalg.svd(R)
    return U @ Vt, dev


def numbers_in(line: str, path: Path, lineno: int, count: int | None, what: str) -> list[float]:
    """Whitespace- or comma-separated numbers of one text line; FileFormatError naming the line."""
    parts = line.replace(",", " ").split()
    if count is not None and len(parts) != count:
        raise FileFormatError(path, f"line {lineno}: expected {count} numbers ({what}), got {len(parts)}: {line.strip()[:80]!r}")
    try:
        return [float(p) for p in parts]
    except ValueError:
        raise FileFormatError(path, f"line {lineno}: not numbers ({what}): {line.strip()[:80]!r}") from None


def index_timestamps(ids: NDArray[np.int64], fps: float, path: Path) -> tuple[NDArray[np.float64], str]:
    """Timestamps [s] of frame numbers ``ids`` (sorted, unique) at ``fps``, and the clock line for the provenance.

    Checked by :func:`rwsdk.core.clock.check_clock` with ``exact_steps`` (a subsampled image set has short and long
    steps, all whole frames); a repeated or unsorted id is a FileFormatError naming ``path``.
    """
    t = np.asarray(ids, dtype=float) / fps
    return t, check_clock(path, t, label=lambda i: f"im_id {int(ids[i])}", exact_steps=True)
