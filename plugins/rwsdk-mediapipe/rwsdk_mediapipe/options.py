"""Validation of the estimator's options, at the boundary, before any work."""

from __future__ import annotations

import numbers
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import FileFormatError, ShapeError, ValidationError

DEFAULTS: dict[str, Any] = {
    "max_num_hands": 2,
    "model_complexity": 1,
    "min_detection_confidence": 0.5,
    "min_tracking_confidence": 0.5,
    "static_image_mode": False,
    "mirrored": False,
    "hand_scale": 1.0,
    "intrinsics": None,
    "depth": None,
    "depth_scale": 1.0,
    "T_world_camera": None,
    "fps": None,
    "max_frames": None,
    "progress": None,
    "cache_dir": None,
    "base_python": None,
}
WORKER_KEYS = ("max_num_hands", "model_complexity", "min_detection_confidence", "min_tracking_confidence", "static_image_mode")


def _real(name: str, v: Any, lo: float, hi: float, lo_open: bool = False) -> float:
    ok = (
        isinstance(v, numbers.Real)
        and not isinstance(v, bool)
        and np.isfinite(v)
        and (v > lo if lo_open else v >= lo)
        and v <= hi
    )
    if not ok:
        raise ValidationError(f"mediapipe_hands option {name}", f"a number in {'(' if lo_open else '['}{lo}, {hi}]", repr(v))
    return float(v)


def _int(name: str, v: Any, choices: range) -> int:
    if isinstance(v, bool) or not isinstance(v, numbers.Integral) or int(v) not in choices:
        raise ValidationError(f"mediapipe_hands option {name}", f"an integer in [{choices.start}, {choices.stop - 1}]", repr(v))
    return int(v)


def check_options(options: dict[str, Any]) -> dict[str, Any]:
    """Defaults filled in and every value checked; unknown names are an error."""
    unknown = sorted(set(options) - set(DEFAULTS))
    if unknown:
        raise ValidationError("mediapipe_hands options", "names among " + ", ".join(sorted(DEFAULTS)), ", ".join(unknown))
    o = {**DEFAULTS, **options}
    o["max_num_hands"] = _int("max_num_hands", o["max_num_hands"], range(1, 3))
    o["model_complexity"] = _int("model_complexity", o["model_complexity"], range(0, 2))
    for k in ("min_detection_confidence", "min_tracking_confidence"):
        o[k] = _real(k, o[k], 0.0, 1.0)
    for k in ("static_image_mode", "mirrored"):
        if not isinstance(o[k], bool):
            raise ValidationError(f"mediapipe_hands option {k}", "True or False", repr(o[k]))
    if o["progress"] is not None and not isinstance(o["progress"], bool):
        raise ValidationError("mediapipe_hands option progress", "True, False or None (auto)", repr(o["progress"]))
    o["hand_scale"] = _real("hand_scale", o["hand_scale"], 0.0, 10.0, lo_open=True)
    o["depth_scale"] = _real("depth_scale", o["depth_scale"], 0.0, 1e3, lo_open=True)
    if o["fps"] is not None:
        o["fps"] = _real("fps", o["fps"], 0.0, 1e4, lo_open=True)
    if o["max_frames"] is not None:
        o["max_frames"] = _int("max_frames", o["max_frames"], range(1, 2**31))
    if o["intrinsics"] is not None:
        K = np.asarray(o["intrinsics"], dtype=float)
        if K.shape != (3, 3) or not np.isfinite(K).all() or K[0, 0] <= 0 or K[1, 1] <= 0:
            raise ShapeError("mediapipe_hands option intrinsics", "a finite (3, 3) K matrix [px] with fx, fy > 0", f"{K.shape}")
        o["intrinsics"] = K
    if o["depth"] is not None:
        if o["intrinsics"] is None:
            raise ValidationError("mediapipe_hands option depth", "intrinsics given too (depth needs K)", "intrinsics=None")
        o["depth"] = load_depth(o["depth"]) * o["depth_scale"]
    if o["T_world_camera"] is not None:
        o["T_world_camera"] = np.asarray(o["T_world_camera"], dtype=float)
    return o


def load_depth(depth: Any) -> NDArray[np.float64]:
    """(T, H, W) depth [depth units] from an array or a ``.npy`` file."""
    if isinstance(depth, (str, Path)):
        path = Path(depth)
        try:
            depth = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise FileFormatError(path, f"cannot read depth as a .npy array: {exc}") from None
        if not isinstance(depth, np.ndarray):
            raise FileFormatError(path, "expected a .npy (T, H, W) depth array, got an .npz archive")
    d = np.asarray(depth)
    if d.ndim != 3 or d.dtype.kind not in "fiu":
        raise ShapeError("mediapipe_hands option depth", "a (T, H, W) numeric depth array", f"shape {d.shape} dtype {d.dtype}")
    return d.astype(np.float64)


def check_depth_matches(depth: NDArray[np.float64], frames: int, width: int, height: int) -> None:
    """Depth maps must be aligned with the video: one per decoded frame, of the video's size."""
    if depth.shape != (frames, height, width):
        raise ShapeError(
            "mediapipe_hands option depth", f"({frames}, {height}, {width}) aligned with the video's frames", f"{depth.shape}"
        )
