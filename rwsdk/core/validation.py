"""Boundary checks shared by every core type.

Each check raises a typed :mod:`rwsdk.errors` exception naming the field and, for per-frame
problems, the first offending frame. Arrays are returned as read-only float64 / bool copies so
core objects are immutable in practice, not only by convention.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rwsdk.conventions import QUATERNION_NORM_TOL, ROTATION_TOL
from rwsdk.errors import (
    LengthMismatchError,
    NonFiniteError,
    QuaternionError,
    RotationError,
    ShapeError,
    TimestampError,
)

Dim = int | None  # None: any length

_T = TypeVar("_T")


def filled(value: _T | None, field: str) -> _T:
    """A field typed optional only for the constructor, which ``__post_init__`` always fills.

    Narrows the type for the checker; a None here would be a bug in the owning ``__post_init__``.
    """
    if value is None:
        raise AssertionError(f"{field} is None after construction; __post_init__ always fills it")
    return value


def frozen(arr: NDArray) -> NDArray:
    """Return ``arr`` (already a private copy) marked read-only."""
    arr.flags.writeable = False
    return arr


_REJECTED_KINDS = {"c": "complex", "M": "datetime64", "m": "timedelta64", "U": "str", "S": "bytes", "V": "void"}


def as_array(field: str, value: ArrayLike, shape: Sequence[Dim], dtype: type = np.float64, n: int | None = None) -> NDArray:
    """Convert to a private, read-only array of ``dtype`` and check its shape.

    ``shape`` lists the expected dimensions, ``None`` for any length; ``n``, when given, is the
    required length of the first dimension (checked before anything is copied, so a huge
    broadcast view fails fast). Complex, date/time and string data are refused rather than cast.
    """
    try:
        view = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise ShapeError(field, f"an array of {np.dtype(dtype).name}", f"{type(value).__name__} ({exc})") from None
    if view.dtype.kind in _REJECTED_KINDS and not (dtype is bool and view.dtype.kind == "b"):
        raise ShapeError(field, f"an array of {np.dtype(dtype).name}", f"{_REJECTED_KINDS[view.dtype.kind]} data ({view.dtype})")
    want = "(" + ", ".join("N" if d is None else str(d) for d in shape) + ")"
    if view.ndim != len(shape) or any(d is not None and d != s for d, s in zip(shape, view.shape)):
        raise ShapeError(field, f"shape {want}", f"shape {view.shape}")
    if n is not None and view.ndim and view.shape[0] != n:
        raise LengthMismatchError(field, f"{n} frames (the length of timestamps)", f"{view.shape[0]} frames")
    try:
        arr: NDArray = np.array(view, dtype=dtype, copy=True)
    except (TypeError, ValueError) as exc:
        raise ShapeError(field, f"an array of {np.dtype(dtype).name}", f"{view.dtype} ({exc})") from None
    return frozen(arr)


def first_bad_frame(bad: NDArray[np.bool_]) -> int:
    """Index along axis 0 of the first frame where ``bad`` holds anywhere."""
    per_frame = bad.reshape(bad.shape[0], -1).any(axis=1) if bad.ndim > 1 else bad
    return int(np.flatnonzero(per_frame)[0])


def check_finite(field: str, arr: NDArray, valid: NDArray[np.bool_] | None = None) -> None:
    """All values finite, or, when ``valid`` (T,) is given, all values of valid frames finite."""
    bad = ~np.isfinite(arr)
    if valid is not None:
        bad = bad & valid.reshape((-1,) + (1,) * (arr.ndim - 1))
    if bad.any():
        frame = first_bad_frame(bad) if arr.ndim >= 1 and arr.shape[0] else None
        raise NonFiniteError(field, "finite values" + (" on valid frames" if valid is not None else ""), "NaN or inf", frame)


def _mask(valid: NDArray[np.bool_] | None, batch_ndim: int) -> NDArray[np.bool_] | bool:
    """Broadcastable per-frame mask over a batch shape whose axis 0 is time."""
    if valid is None:
        return True
    return valid.reshape(valid.shape + (1,) * (batch_ndim - 1))


def check_rotations(field: str, R: NDArray, valid: NDArray[np.bool_] | None = None, tol: float = ROTATION_TOL) -> None:
    """Every (..., 3, 3) matrix (of a valid frame, when ``valid`` is given) is a proper rotation."""
    with np.errstate(invalid="ignore"):
        ortho = np.abs(np.einsum("...ji,...jk->...ik", R, R) - np.eye(3)).max(axis=(-2, -1))
        det = np.linalg.det(np.where(np.isfinite(R), R, 0.0))
    bad = ~((ortho <= tol) & (np.abs(det - 1.0) <= tol)) & _mask(valid, ortho.ndim)
    if np.any(bad):
        idx = np.unravel_index(int(np.flatnonzero(np.ravel(bad))[0]), np.shape(bad))
        frame = int(idx[0]) if np.ndim(bad) else None
        raise RotationError(
            field,
            "a proper rotation (R^T R = I, det R = +1)",
            f"|R^T R - I| = {float(ortho[idx]):.2e}, det = {float(det[idx]):.6f}",
            frame,
        )


def check_poses(field: str, T: NDArray, valid: NDArray[np.bool_] | None = None) -> None:
    """Homogeneous poses (..., 4, 4): finite, last row (0, 0, 0, 1), proper rotation block."""
    check_finite(field, T, valid)
    rows = T[..., 3, :]
    rows_ok = np.all(np.abs(rows - np.array([0.0, 0.0, 0.0, 1.0])) < 1e-9, axis=-1)
    rows_ok = rows_ok | ~np.asarray(_mask(valid, rows_ok.ndim))
    if not np.all(rows_ok):
        frame = first_bad_frame(~rows_ok) if rows_ok.ndim else None
        raise RotationError(field, "last row (0, 0, 0, 1)", "another last row", frame)
    check_rotations(field, T[..., :3, :3], valid)


def check_unit_quaternions(
    field: str, q: NDArray, valid: NDArray[np.bool_] | None = None, tol: float = QUATERNION_NORM_TOL
) -> None:
    """Quaternions (..., 4) of valid frames have unit norm."""
    check_finite(field, q, valid)
    norm = np.linalg.norm(q, axis=-1)
    bad = np.abs(norm - 1.0) > tol
    if valid is not None:
        bad = bad & valid.reshape(valid.shape + (1,) * (bad.ndim - 1))
    if bad.any():
        frame = first_bad_frame(bad) if bad.ndim else None
        got = norm[np.unravel_index(np.flatnonzero(bad.ravel())[0], bad.shape)] if bad.ndim else norm
        raise QuaternionError(field, "unit quaternions (w, x, y, z)", f"norm {float(got):.6f}", frame)


def check_timestamps(field: str, t: NDArray) -> None:
    """Finite and strictly increasing timestamps [s]."""
    check_finite(field, t)
    if len(t) > 1:
        d = np.diff(t)
        if (d <= 0).any():
            i = int(np.flatnonzero(d <= 0)[0]) + 1
            raise TimestampError(field, "strictly increasing timestamps", f"{t[i - 1]!r} then {t[i]!r}", i)


def check_length(field: str, arr: NDArray, n: int) -> None:
    """First dimension equals ``n`` (the number of frames of the owner)."""
    if len(arr) != n:
        raise LengthMismatchError(field, f"{n} frames (the length of timestamps)", f"{len(arr)} frames")


def check_range(field: str, arr: NDArray, lo: float, hi: float, valid: NDArray[np.bool_] | None = None) -> None:
    """Finite values within [lo, hi] (on valid frames when ``valid`` is given)."""
    check_finite(field, arr, valid)
    bad = (arr < lo) | (arr > hi)
    if valid is not None:
        bad = bad & valid.reshape(valid.shape + (1,) * (arr.ndim - 1))
    if bad.any():
        frame = first_bad_frame(bad)
        raise ShapeError(
            field, f"values in [{lo}, {hi}]", f"{arr[np.unravel_index(np.flatnonzero(bad.ravel())[0], bad.shape)]!r}", frame
        )


def check_choice(field: str, value: str, choices: Sequence[str]) -> None:
    """``value`` is one of ``choices``."""
    if value not in choices:
        from rwsdk.errors import ValidationError

        raise ValidationError(field, "one of " + ", ".join(repr(c) for c in choices), repr(value))
