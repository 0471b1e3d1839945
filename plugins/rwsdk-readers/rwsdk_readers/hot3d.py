"""HOT3D reader: a recording folder (UmeTrack hands + dynamic objects) -> :class:`rwsdk.HOIDemo`.

Reads ``umetrack_hand_pose_trajectory.jsonl`` with ``umetrack_hand_user_profile.json`` (hands, by
forward kinematics on the UmeTrack skeleton: no MANO), ``dynamic_objects.csv`` (objects),
``metadata.json`` (headset, which fixes the world's up axis), ``masks/mask_hand_pose_available.csv``
and ``masks/mask_object_pose_available.csv`` when present, and the object library (names, meshes).
The files list every camera stream's timestamp (RGB, then the SLAM pair ~90 us later); the demo has one
frame per capture instant (:mod:`rwsdk_readers.hot3d_framesets`).
See docs/readers/hot3d.md.
"""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from rwsdk.core.demo import HOIDemo
from rwsdk.core.hand import HandTrack
from rwsdk.errors import FileFormatError, ValidationError
from rwsdk_readers._common import check_clock
from rwsdk_readers.hot3d_files import QuatStats, read_json, read_mask_csv, read_pose_csv
from rwsdk_readers.hot3d_framesets import (
    Dropped,
    Framesets,
    describe,
    group,
    hands_on_framesets,
    mask_on_framesets,
    objects_on_framesets,
)
from rwsdk_readers.hot3d_hands import HAND_SIDE, HANDS_FILE, hand_tracks, read_hands
from rwsdk_readers.hot3d_objects import find_library, object_tracks

OBJECTS_FILE: Final = "dynamic_objects.csv"
R_Z_UP: Final = {"z": np.eye(3), "y": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])}
WORLD_UP_OF_HEADSET: Final = {"Aria": "z", "Quest3": "y"}
FRAME_READ: Final = {
    "z": "HOT3D world of an Aria recording: the Aria MPS world, gravity-aligned, z up (gravity (0, 0, -9.81))",
    "y": "HOT3D world of a Quest3 recording: y up (floor at y = 0)",
}
OPTIONS: Final = ("object_library", "align", "world_up", "use_masks")
for _R in R_Z_UP.values():
    _R.setflags(write=False)


def _world_up(path: Path, option: str | None) -> tuple[str, str | None]:
    """('z' | 'y', headset name): from the option, else from metadata.json's ``headset``."""
    headset = None
    meta = path / "metadata.json"
    if meta.is_file():
        doc = read_json(meta)
        headset = doc.get("headset") if isinstance(doc, dict) else None
    if option is not None:
        if option not in R_Z_UP:
            raise ValidationError("hot3d.read(world_up)", "'z' or 'y'", repr(option))
        return option, headset
    if headset not in WORLD_UP_OF_HEADSET:
        raise FileFormatError(
            meta,
            f"headset {headset!r} is not one of {sorted(WORLD_UP_OF_HEADSET)}, so the world's up axis is unknown; "
            "pass world_up='z' or 'y'",
        )
    return WORLD_UP_OF_HEADSET[headset], headset


def _timeline(hand_ns: NDArray[np.int64] | None, object_ns: list[NDArray[np.int64]], align: str) -> NDArray[np.int64]:
    """Raw timestamps [ns] the frames are made of: the hand stream's, or the union of every stream's (before
    they are grouped into capture instants, :mod:`rwsdk_readers.hot3d_framesets`)."""
    if align == "hands" and hand_ns is not None:
        return hand_ns
    parts = ([hand_ns] if hand_ns is not None else []) + object_ns
    return np.unique(np.concatenate(parts)) if parts else np.zeros(0, np.int64)


def _apply_mask(path: Path, fs: Framesets, valid: list[NDArray[np.bool_]], expected: int, what: str) -> list[str]:
    """Apply a HOT3D availability mask (True where ALL ``expected`` tracks of its kind have a pose) in place.

    The mask lists every camera's timestamp; a frame takes the AND over its frameset's. Where it is False and
    every track has a sample, the file says one of them is wrong without saying which: all are marked invalid.
    Where it is True and a track lacks a sample, the data disagree: a warning, the track stays invalid.
    Frames the mask does not list are left as they are.
    """
    timeline = fs.times_ns
    mask = mask_on_framesets(read_mask_csv(path), fs)
    listed = np.array([int(t) in mask for t in timeline], bool)
    value = np.array([mask.get(int(t), False) for t in timeline], bool)
    all_present = np.logical_and.reduce(valid) if len(valid) == expected and valid else np.zeros(len(timeline), bool)
    veto = listed & ~value & all_present
    for v in valid:
        v[veto] = False
    notes = [f"{path.name}: applied, {int(veto.sum())} frames with every {what} sampled but the mask False marked invalid"]
    clash = listed & value & ~all_present
    if clash.any():
        warnings.warn(f"{path}: mask True on {int(clash.sum())} frames where some {what} has no pose", UserWarning, stacklevel=4)
        notes.append(f"{path.name}: True on {int(clash.sum())} frames lacking a {what} pose (kept invalid)")
    return notes


def _is_recording(p: Path) -> bool:
    return p.is_dir() and ((p / HANDS_FILE).is_file() or (p / OBJECTS_FILE).is_file())


def recording_dir(path: Path) -> Path | None:
    """The recording folder ``path`` points at: the folder itself, one of its files
    (``umetrack_hand_pose_trajectory.jsonl``, ``dynamic_objects.csv``), or a dataset folder
    holding exactly one recording (e.g. beside its ``object_library``). None otherwise."""
    path = Path(path)
    if _is_recording(path):
        return path
    if path.is_file() and path.name in (HANDS_FILE, OBJECTS_FILE) and _is_recording(path.parent):
        return path.parent
    if path.is_dir():
        subs = [c for c in sorted(path.iterdir()) if _is_recording(c)]
        if len(subs) == 1:
            return subs[0]
    return None


class Hot3dReader:
    """Reader plugin ``hot3d``: one HOT3D recording folder -> a world-frame, z-up :class:`HOIDemo`."""

    name = "hot3d"

    def sniff(self, path: Path) -> bool:
        """A recording folder (holding ``umetrack_hand_pose_trajectory.jsonl`` and/or
        ``dynamic_objects.csv``), one of those files, or a folder holding exactly one recording."""
        try:
            return recording_dir(Path(path)) is not None
        except (OSError, TypeError, ValueError):
            return False

    def describe(self) -> dict[str, str]:
        return {
            "format": "HOT3D recording folder (facebookresearch/hot3d), Aria or Quest3",
            "quaternion_order_read": "wxyz (q_wxyz in the hand JSON lines, q_wo_w..q_wo_z in the CSVs)",
            "frame_read": "HOT3D world: z up for Aria (MPS world), y up for Quest3 (from metadata.json headset)",
            "converts": "world to z up by an exact rotation (identity for Aria, R_x(+90 deg) for Quest3); ns -> s; "
            "the camera streams' timestamps of one capture instant (within 1 ms) -> one frame; "
            "UmeTrack wrist + 22 joint angles -> 21 MediaPipe keypoints by forward kinematics (mm profile -> m); "
            "hand id 0 -> left, 1 -> right; quaternions within 1e-3 of unit norm renormalised",
            "options": "object_library=PATH, align='union'|'hands', world_up='z'|'y', use_masks=True",
        }

    def read(self, path: Path, **options: Any) -> HOIDemo:
        """Read one recording folder. Options: see :meth:`describe` and docs/readers/hot3d.md."""
        unknown = sorted(set(options) - set(OPTIONS))
        if unknown:
            raise ValidationError("hot3d.read options", f"a subset of {list(OPTIONS)}", f"{unknown}")
        align = options.get("align", "union")
        if align not in ("union", "hands"):
            raise ValidationError("hot3d.read(align)", "'union' or 'hands'", repr(align))
        path = recording_dir(Path(path)) or Path(path)
        hands_path, objects_path = path / HANDS_FILE, path / OBJECTS_FILE
        if not path.is_dir():
            raise FileFormatError(path, "not a directory (expected a HOT3D recording folder)")
        if not hands_path.is_file() and not objects_path.is_file():
            raise FileFormatError(path, f"holds neither {HANDS_FILE} nor {OBJECTS_FILE}")
        up, headset = _world_up(path, options.get("world_up"))
        R = R_Z_UP[up]
        use_masks = bool(options.get("use_masks", True))
        conversions = ["timestamps: integer ns -> float64 s (ns * 1e-9), HOT3D device clock kept (no offset)"]
        conversions.append(
            "world: identity, the HOT3D Aria world is already z up"
            if up == "z"
            else "world: y up -> z up by R_x(+90 deg), (x, y, z) -> (x, -z, y)"
        )
        stream = None
        hand_ns = None
        if hands_path.is_file():
            skeleton, stream, hand_ns = read_hands(path)
        stats = stream.quats if stream is not None else QuatStats()
        objects_raw = read_pose_csv(objects_path, stats) if objects_path.is_file() else {}
        raw = _timeline(hand_ns, [np.asarray(tr.timestamps_ns, dtype=np.int64) for tr in objects_raw.values()], align)
        if len(raw) == 0:
            raise FileFormatError(path, f"no hand or object samples on the timeline (align={align!r})")
        on_hands = align == "hands" and hand_ns is not None
        fs = group(raw)
        timeline = fs.times_ns
        dropped = Dropped()
        if stream is not None:
            stream, hand_ns = hands_on_framesets(stream, fs, dropped)
        objects_raw = objects_on_framesets(objects_path, objects_raw, fs, dropped)
        conversions.append(describe(fs, "the hand stream" if on_hands else "the hand and object files", dropped))
        conversions.append(
            f"timeline: {'the hand stream' if on_hands else 'union of the hand and object timestamps'}; "
            "a track is invalid where it has no sample (no interpolation)"
        )
        conversions.append(
            check_clock(
                path, timeline * 1e-9, label=lambda i: f"frame {i} ({timeline[i]} ns)",
                hint="" if on_hands else "if the objects are on another clock than the hands, pass align='hands'",
            )
        )  # fmt: skip
        hands: dict[str, dict] = {}
        if stream is not None:
            hands, notes = hand_tracks(skeleton, stream, hand_ns, timeline, R)
            conversions += notes
            mask_path = path / "masks" / "mask_hand_pose_available.csv"
            if use_masks and hands and mask_path.is_file():
                conversions += _apply_mask(mask_path, fs, [h["valid"] for h in hands.values()], len(HAND_SIDE), "hand")
        library = find_library(path, options.get("object_library"))
        objects, notes = object_tracks(objects_path, objects_raw, timeline, R, library)
        conversions += notes
        mask_path = path / "masks" / "mask_object_pose_available.csv"
        if use_masks and objects and mask_path.is_file():
            valid = [o.valid.copy() for o in objects]
            conversions += _apply_mask(mask_path, fs, valid, len(objects), "object")
            objects = [dataclasses.replace(o, valid=v) for o, v in zip(objects, valid)]
        conversions.append(
            "quaternions: read (w, x, y, z), kept scalar-first, each divided by its norm; "
            f"{stats.renormalised} off unit norm by more than 1e-9 (max | |q| - 1 | = {stats.max_deviation:.2e}, tolerance 1e-3)"
        )
        seconds = timeline.astype(np.float64) * 1e-9
        tracks = tuple(HandTrack(side, seconds, **fields) for side, fields in hands.items())
        provenance = {
            "dataset": "HOT3D",
            "license": "Apache-2.0",
            "source": str(path),
            "recording": path.name,
            "headset": headset,
            "quaternion_order_read": "wxyz",
            "frame_read": FRAME_READ[up],
            "hand_model": "UmeTrack (umetrack_hand_user_profile.json); MANO files not read",
            "hand_ids": dict(HAND_SIDE),
            "alignment": align,
            "object_library": None if library.root is None else str(library.root),
            "object_library_source": library.source,
            "conversions": conversions,
        }
        return HOIDemo(seconds, tracks, tuple(objects), frame="world", provenance=provenance)
