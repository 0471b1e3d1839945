"""Load (T, 21, 3) keypoint arrays from .npy / .npz files and classify their missing values.

Kept apart from the reader so that both the array checks and the NaN rules read in one place.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import HAND_KEYPOINT_NAMES, NUM_HAND_KEYPOINTS
from rwsdk.errors import FileFormatError
from rwsdk.io.input_files import ARRAY_ERRORS, check_array_file

NATIVE_HEADER_ENTRY = "__rwsdk__.npy"  # rwsdk native files are .npz too: never claim them
MAX_KEYPOINT_BYTES = 2 * 2**30
"""Largest array [bytes] a keypoint file may claim (2 GiB: 1.4 M frames of (21, 3) float64); refused before loading."""
MAX_TIMESTAMP_S = 1e11
"""Largest |timestamp| [s] accepted (3000 years: epoch seconds fit, 1e300 does not)."""
_AXES = "xyz"


@dataclass(frozen=True, eq=False)
class KeypointFile:
    """Arrays found in a keypoint file.

    Attributes:
        keypoints: (T, 21, 3) float64 [file units, m expected].
        timestamps: (T,) [s] or None.
        side: ``"left"`` / ``"right"`` or None.
        valid: (T,) bool or None.
    """

    keypoints: NDArray[np.float64]
    timestamps: NDArray[np.float64] | None = None
    side: str | None = None
    valid: NDArray[np.bool_] | None = None


def npy_shape(fh) -> tuple[tuple[int, ...], np.dtype] | None:
    """(shape, dtype) from an open .npy stream's header only, or None if it is not a .npy."""
    try:
        version = np.lib.format.read_magic(fh)
        readers = {(1, 0): np.lib.format.read_array_header_1_0, (2, 0): np.lib.format.read_array_header_2_0}
        if version not in readers:
            return None
        shape, _, dtype = readers[version](fh)  # header only, no data
    except (ValueError, OSError, EOFError, SyntaxError):
        return None
    return tuple(shape), dtype


def looks_like_keypoints(shape: tuple[int, ...], dtype: np.dtype) -> bool:
    return len(shape) == 3 and shape[0] >= 1 and shape[1:] == (NUM_HAND_KEYPOINTS, 3) and dtype.kind in "fiu"


def _keypoint_array(path: Path, arr: np.ndarray, what: str) -> NDArray[np.float64]:
    if arr.dtype.kind not in "fiu":
        raise FileFormatError(path, f"{what}: expected a real numeric array, got dtype {arr.dtype}")
    if arr.ndim != 3 or arr.shape[1:] != (NUM_HAND_KEYPOINTS, 3) or arr.shape[0] < 1:
        raise FileFormatError(path, f"{what}: expected shape (T, 21, 3) with T >= 1 [m, MediaPipe order], got shape {arr.shape}")
    return arr.astype(np.float64)


def load_keypoint_file(path: Path) -> KeypointFile:
    """Read a .npy array or a .npz with ``keypoints`` and optional ``timestamps``, ``side``, ``valid``.

    A file whose array headers claim more than :data:`MAX_KEYPOINT_BYTES` (or more than they hold) is refused
    before anything is allocated; a damaged member is a :class:`FileFormatError`.
    """
    check_array_file(path, MAX_KEYPOINT_BYTES)
    try:
        data = np.load(path, allow_pickle=False)
        if isinstance(data, np.ndarray):
            return KeypointFile(_keypoint_array(path, data, "array"))
        return _from_npz(path, data)
    except FileFormatError:
        raise
    except ARRAY_ERRORS as exc:
        raise FileFormatError(path, f"cannot read as .npy / .npz without pickles: {type(exc).__name__}: {exc}") from None


def _from_npz(path: Path, data: np.lib.npyio.NpzFile) -> KeypointFile:
    with data:
        if "keypoints" not in data.files:
            raise FileFormatError(path, f"no 'keypoints' array in the .npz (found {sorted(data.files)})")
        kp = _keypoint_array(path, data["keypoints"], "keypoints")
        T = len(kp)
        ts = valid = side = None
        if "timestamps" in data.files:
            ts = np.asarray(data["timestamps"])
            if ts.shape != (T,) or ts.dtype.kind not in "fiu":
                raise FileFormatError(
                    path, f"timestamps: expected shape ({T},) [s] numbers, got shape {ts.shape} dtype {ts.dtype}"
                )
            ts = ts.astype(np.float64)
            bad = np.flatnonzero(~np.isfinite(ts))
            if bad.size:
                raise FileFormatError(path, f"timestamps: not finite at frame {int(bad[0])}")
            big = np.flatnonzero(np.abs(ts) > MAX_TIMESTAMP_S)
            if big.size:
                i = int(big[0])
                raise FileFormatError(
                    path, f"timestamps: {float(ts[i])!r} s at frame {i}, beyond the limit of {MAX_TIMESTAMP_S:g} s"
                )
            steps = np.flatnonzero(np.diff(ts) <= 0)
            if steps.size:
                i = int(steps[0]) + 1
                raise FileFormatError(path, f"timestamps: not strictly increasing at frame {i} ({ts[i - 1]!r} then {ts[i]!r})")
        if "valid" in data.files:
            valid = np.asarray(data["valid"])
            if valid.shape != (T,) or valid.dtype != np.bool_:
                raise FileFormatError(path, f"valid: expected a ({T},) bool array, got shape {valid.shape} dtype {valid.dtype}")
        if "side" in data.files:
            raw = np.asarray(data["side"])
            if raw.shape != () or raw.dtype.kind != "U":
                raise FileFormatError(
                    path, f"side: expected a string scalar 'left' or 'right', got shape {raw.shape} dtype {raw.dtype}"
                )
            side = str(raw)
    return KeypointFile(kp, ts, side, valid)


def missing_keypoints(path: Path, kp: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(T, 21) True where a keypoint is missing, i.e. NaN in all three coordinates.

    Any other non-finite value (inf, or NaN in only some coordinates of a keypoint) is an error:
    only a whole NaN row says "this keypoint was not detected".
    """
    nan = np.isnan(kp)
    inf = np.isinf(kp)
    if inf.any():
        t, k, c = (int(i) for i in np.argwhere(inf)[0])
        raise FileFormatError(
            path,
            f"frame {t}, keypoint {k} ({HAND_KEYPOINT_NAMES[k]}), {_AXES[c]}: {kp[t, k, c]} (inf); "
            "only a NaN row marks a missing keypoint",
        )
    partial = nan.any(axis=2) & ~nan.all(axis=2)
    if partial.any():
        t, k = (int(i) for i in np.argwhere(partial)[0])
        which = ", ".join(a for a, n in zip(_AXES, nan[t, k]) if n)
        raise FileFormatError(
            path,
            f"frame {t}, keypoint {k} ({HAND_KEYPOINT_NAMES[k]}): NaN in {which} only; "
            "a missing keypoint must be NaN in x, y and z",
        )
    return nan.all(axis=2)
