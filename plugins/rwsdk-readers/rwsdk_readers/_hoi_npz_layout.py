"""The ``hoi_npz`` layout: which keys a file may hold, their shapes, and their checks (every failure names the key).

Arrays are checked from their .npy headers (shape, dtype) before any is loaded, and the archive's uncompressed
size is bounded, so a hostile file cannot make the reader allocate what it cannot hold.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import HAND_SIDES
from rwsdk.core.validation import check_poses
from rwsdk.errors import FileFormatError, ValidationError
from rwsdk_readers._common import MAX_RATE_HZ
from rwsdk_readers._mano_keypoints import NUM_MANO_JOINTS, NUM_MANO_VERTS
from rwsdk_readers._npy_keypoints import NATIVE_HEADER_ENTRY, npy_shape

MAX_FILE_BYTES: Final = 2 * 1024**3
"""Refused above this many bytes, on disk or uncompressed (2 GiB: ~ 230 k frames of two MANO meshes in float32)."""
MAX_FRAMES: Final = 1_000_000
MAX_OBJECTS: Final = 256
UP_AXES: Final = ("x", "y", "z")
HAND_SIZE_RANGE_M: Final = (0.03, 0.3)
"""Plausible median wrist -> middle-MCP distance [m]: outside it the lengths are not metres (mm, cm)."""
MAX_KNUCKLE_GAP_M: Final = 0.045
"""Largest plausible median distance between neighbouring MCPs [m] (about 2 cm on an adult hand, the palm being
rigid): above it the joints are not in MANO order (often: they were written in MediaPipe / OpenPose order)."""
HAND_FORMS: Final = ("joints", "mano_verts")
HAND_EXTRAS: Final = ("valid", "mano_pose", "mano_betas", "mano_trans", "mano_faces")
KNOWN_KEYS: Final = (
    "fps",
    "up_axis",
    "object_names",
    "object_poses",
    "object_meshes",
    *(f"{s}_{k}" for s in HAND_SIDES for k in HAND_FORMS + HAND_EXTRAS),
)


@dataclass(frozen=True, eq=False)
class HandArrays:
    """One side as stored: ``form`` ``"joints"`` (points (T, 21, 3), MANO order) or ``"mano_verts"`` (T, 778, 3) [m]."""

    side: str
    form: str
    points: NDArray[np.float64]
    valid: NDArray[np.bool_]
    mano_pose: NDArray[np.float64] | None
    mano_betas: NDArray[np.float64] | None


@dataclass(frozen=True, eq=False)
class ObjectArrays:
    """Objects as stored: names (K,), poses (K, T, 4, 4) object -> file world, meshes (K,) resolved paths or None."""

    names: tuple[str, ...]
    poses: NDArray[np.float64]
    meshes: tuple[str | None, ...]


def archive_headers(path: Path) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """key -> (shape, dtype) from the .npy headers of the archive, after the size checks; raises FileFormatError."""
    if not path.is_file():  # a folder, a FIFO or a device: never opened (a FIFO would block)
        raise FileFormatError(path, "not a regular file" if path.exists() else "no such file")
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise FileFormatError(path, f"{size} bytes: over the hoi_npz limit of {MAX_FILE_BYTES} bytes")
        with zipfile.ZipFile(path) as z:
            infos = z.infolist()
            total = sum(i.file_size for i in infos)
            if total > MAX_FILE_BYTES:
                raise FileFormatError(path, f"{total} bytes uncompressed: over the hoi_npz limit of {MAX_FILE_BYTES} bytes")
            out = {}
            for info in infos:
                if not info.filename.endswith(".npy"):
                    raise FileFormatError(path, f"archive entry {info.filename!r} is not a .npy array")
                with z.open(info) as fh:
                    head = npy_shape(fh)
                key = info.filename[:-4]
                if head is None:
                    raise FileFormatError(path, f"{key}: not a readable .npy array header")
                out[key] = head
    except (OSError, zipfile.BadZipFile, EOFError, ValueError) as exc:
        raise FileFormatError(path, f"not a readable .npz archive: {exc}") from None
    if NATIVE_HEADER_ENTRY[:-4] in out:
        raise FileFormatError(path, "an rwsdk native file, not hoi_npz: read it with the native reader")
    unknown = sorted(set(out) - set(KNOWN_KEYS))
    if unknown:
        raise FileFormatError(path, f"unknown keys {unknown}; hoi_npz keys are {list(KNOWN_KEYS)}")
    for key, (shape, dtype) in out.items():
        if dtype.hasobject:
            raise FileFormatError(path, f"{key}: object arrays (pickles) are refused")
        if len(shape) and (shape[0] > MAX_FRAMES or (key.startswith("object_") and shape[0] > MAX_OBJECTS)):
            raise FileFormatError(path, f"{key}: shape {shape} is over the limits ({MAX_FRAMES} frames, {MAX_OBJECTS} objects)")
    return out


def frame_rate(path: Path, fps: np.ndarray) -> float:
    if fps.shape != () or fps.dtype.kind not in "fiu" or not np.isfinite(fps) or not 0 < float(fps) <= MAX_RATE_HZ:
        raise FileFormatError(path, f"fps: expected a number in (0, {MAX_RATE_HZ:g}] [Hz] (shape ()), got {fps!r}")
    return float(fps)


def up_axis(path: Path, raw: np.ndarray | None) -> str:
    if raw is None:
        raise FileFormatError(path, "up_axis: missing; say which world axis points up ('x', 'y' or 'z')")
    if raw.shape != () or raw.dtype.kind != "U" or str(raw) not in UP_AXES:
        raise FileFormatError(path, f"up_axis: expected one of {UP_AXES} (a string scalar), got {raw!r}")
    return str(raw)


def _numbers(path: Path, key: str, a: np.ndarray, shape: tuple[int | None, ...]) -> NDArray[np.float64]:
    ok = a.ndim == len(shape) and all(s is None or s == n for s, n in zip(shape, a.shape))
    if a.dtype.kind not in "fiu" or not ok:
        want = "(" + ", ".join("?" if s is None else str(s) for s in shape) + ")"
        raise FileFormatError(path, f"{key}: expected real numbers of shape {want}, got shape {a.shape} dtype {a.dtype}")
    return a.astype(np.float64)


def hand_arrays(path: Path, side: str, data: dict[str, np.ndarray], before: HandArrays | None) -> HandArrays | None:
    """The side's arrays, checked against each other and against ``before``, the other side's (same frame count)."""
    T = None if before is None else len(before.points)
    forms = [f for f in HAND_FORMS if f"{side}_{f}" in data]
    present = [k for k in KNOWN_KEYS if k.startswith(f"{side}_") and k in data]
    if not forms:
        if present:
            raise FileFormatError(path, f"{present}: {side} hand data without {side}_joints or {side}_mano_verts")
        return None
    if len(forms) == 2:
        raise FileFormatError(path, f"{side}_joints and {side}_mano_verts: give one form per side, not both")
    form = forms[0]
    key = f"{side}_{form}"
    n = NUM_MANO_JOINTS if form == "joints" else NUM_MANO_VERTS
    pts = _numbers(path, key, data[key], (None, n, 3))
    if len(pts) < 1 or (T is not None and len(pts) != T):
        want = ">= 1" if before is None else f"{T}, as {before.side}_{before.form}"
        raise FileFormatError(path, f"{key}: {len(pts)} frames, expected {want}")
    T = len(pts)
    valid = np.ones(T, bool)
    if f"{side}_valid" in data:
        v = data[f"{side}_valid"]
        if v.shape != (T,) or v.dtype != np.bool_:
            raise FileFormatError(path, f"{side}_valid: expected a ({T},) bool array, got shape {v.shape} dtype {v.dtype}")
        valid = v.copy()
    bad = np.flatnonzero(valid & ~np.isfinite(pts).all(axis=(1, 2)))
    if bad.size:
        raise FileFormatError(path, f"{key}: NaN or inf at frame {int(bad[0])}, a frame {side}_valid marks valid")
    pose = betas = None
    if f"{side}_mano_pose" in data:
        pose = _numbers(path, f"{side}_mano_pose", data[f"{side}_mano_pose"], (T, None))
    if f"{side}_mano_betas" in data:
        betas = _numbers(path, f"{side}_mano_betas", data[f"{side}_mano_betas"], (None,))
    for extra, a in ((f"{side}_mano_pose", pose), (f"{side}_mano_betas", betas)):
        if a is not None and not np.isfinite(a if a.ndim == 1 else a[valid]).all():
            raise FileFormatError(path, f"{extra}: NaN or inf on a valid frame")
    return HandArrays(side, form, pts, valid, pose, betas)


def check_hand_shape(path: Path, key: str, kp: NDArray[np.float64], valid: NDArray[np.bool_]) -> None:
    """Refuse keypoints (T, 21, 3), MediaPipe order, that are not a hand in metres: wrong unit or wrong joint order."""
    if not valid.any():
        return
    k = kp[valid]
    size = float(np.median(np.linalg.norm(k[:, 9] - k[:, 0], axis=-1)))
    lo, hi = HAND_SIZE_RANGE_M
    if not lo <= size <= hi:
        raise FileFormatError(path, f"{key}: median wrist - middle MCP distance {size:.4g}, not a hand's in metres ({lo}-{hi} m)")
    gaps = [float(np.median(np.linalg.norm(k[:, a] - k[:, b], axis=-1))) for a, b in ((5, 9), (9, 13), (13, 17))]
    if max(gaps) > MAX_KNUCKLE_GAP_M:
        raise FileFormatError(
            path,
            f"{key}: neighbouring knuckles (MCPs) {max(gaps) * 1000:.0f} mm apart (median), at most "
            f"{MAX_KNUCKLE_GAP_M * 1000:.0f} mm on a hand: not MANO joint order (MediaPipe order written?)",
        )


def _strings(path: Path, key: str, a: np.ndarray, k: int | None) -> tuple[str, ...]:
    if a.dtype.kind != "U" or a.ndim != 1 or (k is not None and len(a) != k):
        want = f"({k},)" if k is not None else "(K,)"
        raise FileFormatError(path, f"{key}: expected {want} strings, got shape {a.shape} dtype {a.dtype}")
    return tuple(str(s) for s in a)


def mesh_path(path: Path, key: str, rel: str) -> str:
    """``rel`` resolved against the file's folder; refused unless it stays inside it (symlinks resolved) and exists."""
    folder = path.resolve().parent
    if not rel or Path(rel).is_absolute():
        raise FileFormatError(path, f"{key}: {rel!r} must be a non-empty path relative to the file's folder")
    target = (folder / rel).resolve()
    if not target.is_relative_to(folder):
        raise FileFormatError(path, f"{key}: {rel!r} resolves to {target}, outside the file's folder {folder} (refused)")
    if not target.is_file():
        raise FileFormatError(path, f"{key}: {rel!r}: no such file in {folder}")
    return str(target)


def object_arrays(path: Path, data: dict[str, np.ndarray], T: int) -> ObjectArrays | None:
    keys = [k for k in ("object_names", "object_poses", "object_meshes") if k in data]
    if not keys:
        return None
    if "object_poses" not in data or "object_names" not in data:
        raise FileFormatError(path, f"{keys}: objects need both object_names (K,) and object_poses (K, T, 4, 4)")
    names = _strings(path, "object_names", data["object_names"], None)
    if not names or len(set(names)) != len(names) or not all(names):
        raise FileFormatError(path, f"object_names: expected K >= 1 distinct non-empty names, got {list(names)}")
    poses = _numbers(path, "object_poses", data["object_poses"], (len(names), T, 4, 4))
    for k, name in enumerate(names):
        try:
            check_poses(f"object_poses[{k}] ({name})", poses[k])
        except ValidationError as exc:
            raise FileFormatError(path, f"object_poses[{k}] ({name}): not a rigid pose: {exc}") from None
    meshes: tuple[str | None, ...] = (None,) * len(names)
    if "object_meshes" in data:
        rel = _strings(path, "object_meshes", data["object_meshes"], len(names))
        meshes = tuple(mesh_path(path, f"object_meshes[{k}]", r) for k, r in enumerate(rel))
    return ObjectArrays(names, poses, meshes)
