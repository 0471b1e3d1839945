"""HOT3D objects: the object library (names, meshes) and per-uid tracks on the demo's timeline."""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import pose_from_quat_wxyz
from rwsdk.core.object import ObjectTrack
from rwsdk.errors import FileFormatError
from rwsdk_readers.hot3d_files import PoseTrack, as_arrays, read_json

LIBRARY_DIR = "object_library"
INSTANCE_FILE = "instance.json"
TAG_KEYS = ("instance_type", "motion_type", "rigidity")


@dataclass(frozen=True)
class ObjectLibrary:
    """Where names and meshes come from: ``root`` (None when no library was found) and its instances."""

    root: Path | None
    source: str  # "option", "sibling of the recording", "sibling of the recording's parent", "not found"
    instances: dict[str, dict]

    def mesh(self, uid: str) -> str | None:
        """``<root>/<uid>.glb`` [m] when the file exists, else None."""
        if self.root is None:
            return None
        path = self.root / f"{uid}.glb"
        inside = path.resolve().is_relative_to(self.root.resolve())  # a uid is never a path out of the library
        return str(path) if inside and path.is_file() else None


def find_library(recording: Path, option: str | Path | None) -> ObjectLibrary:
    """The library named by ``option``, else ``object_library/`` next to the recording or its parent."""
    if option is not None:
        root, source = Path(option), "option"
        if not root.is_dir():
            raise FileFormatError(root, "object_library option: no such directory")
    else:
        candidates = [
            (recording.parent / LIBRARY_DIR, "sibling of the recording"),
            (recording.parent.parent / LIBRARY_DIR, "sibling of the recording's parent"),
        ]
        found = [(p, s) for p, s in candidates if p.is_dir()]
        if not found:
            return ObjectLibrary(None, "not found", {})
        root, source = found[0]
    doc = read_json(root / INSTANCE_FILE)
    if not isinstance(doc, dict) or not all(isinstance(v, dict) for v in doc.values()):
        raise FileFormatError(root / INSTANCE_FILE, "expected an object uid -> {instance_name, ...}")
    return ObjectLibrary(root.resolve(), source, {str(k): v for k, v in doc.items()})


def _names(uids: list[str], library: ObjectLibrary) -> tuple[dict[str, str], list[str]]:
    """uid -> unique demo name (instance_name; the uid where the library lacks it) and notes."""
    notes = []
    raw = {}
    for uid in uids:
        name = library.instances.get(uid, {}).get("instance_name")
        if not isinstance(name, str) or not name:
            raw[uid] = uid
            notes.append(f"object {uid}: no instance_name in the object library, named by its uid")
        else:
            raw[uid] = name
    counts: dict[str, int] = {}
    for name in raw.values():
        counts[name] = counts.get(name, 0) + 1
    out = {}
    for uid, name in raw.items():
        out[uid] = f"{name}_{uid}" if counts[name] > 1 and name != uid else name
        if out[uid] != name:
            notes.append(f"object {uid}: instance_name {name!r} is shared by several uids, named {out[uid]!r}")
    return out, notes


def sort_samples(
    path: Path, uid: str, track: PoseTrack
) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64], bool]:
    """Samples of one uid in time order: (N,) ns, (N, 3) t [m], (N, 4) q (w, x, y, z); and whether they were reordered.

    Two samples of one uid at the same timestamp are refused (lines named).
    """
    ts = np.asarray(track.timestamps_ns, dtype=np.int64)
    order = np.argsort(ts, kind="stable")
    sorted_ts = ts[order]
    dup = np.flatnonzero(np.diff(sorted_ts) == 0)
    if len(dup):
        a, b = order[dup[0]], order[dup[0] + 1]
        raise FileFormatError(
            path, f"lines {track.lines[a]} and {track.lines[b]}: object {uid} has two poses at timestamp {sorted_ts[dup[0]]} ns"
        )
    t, q = as_arrays(track)
    return sorted_ts, t[order], q[order], bool((order != np.arange(len(order))).any())


def object_tracks(
    path: Path, tracks: dict[str, PoseTrack], timeline_ns: NDArray[np.int64], R_up: NDArray[np.float64], library: ObjectLibrary
) -> tuple[list[ObjectTrack], list[str]]:
    """One ObjectTrack per uid on ``timeline_ns``; frames without an exact sample are invalid (NaN).

    ``R_up``: (3, 3) rotation from the HOT3D world to the SDK's z-up world. Returns the tracks and notes
    for ``provenance["conversions"]`` (dropped samples, reordering, naming).
    """
    seconds = timeline_ns.astype(np.float64) * 1e-9
    names, notes = _names(list(tracks), library)
    out = []
    for uid, track in tracks.items():
        ts, t, q, reordered = sort_samples(path, uid, track)
        if reordered:
            notes.append(f"object {uid}: rows not in time order in {path.name}, sorted by timestamp")
        idx = np.searchsorted(timeline_ns, ts)
        hit = (idx < len(timeline_ns)) & (timeline_ns[np.minimum(idx, len(timeline_ns) - 1)] == ts)
        if (~hit).any():
            notes.append(
                f"object {uid}: {int((~hit).sum())} of {len(ts)} samples at timestamps off the timeline dropped "
                "(no interpolation)"
            )
        poses = np.full((len(timeline_ns), 4, 4), np.nan)
        valid = np.zeros(len(timeline_ns), bool)
        world = pose_from_quat_wxyz(t[hit], q[hit])
        world[:, :3, :3] = R_up @ world[:, :3, :3]
        world[:, :3, 3] = world[:, :3, 3] @ R_up.T
        poses[idx[hit]] = world
        valid[idx[hit]] = True
        info = library.instances.get(uid, {})
        tags = tuple(str(info[k]) for k in TAG_KEYS if isinstance(info.get(k), str))
        mesh = library.mesh(uid)
        if library.root is not None and mesh is None:
            notes.append(f"object {uid} ({names[uid]}): no mesh {uid}.glb in the object library")
        out.append(ObjectTrack(names[uid], seconds, poses, valid, mesh=mesh, tags=tags, uid=uid))
    if library.root is None and tracks:
        warnings.warn(
            f"{path.parent}: no object_library found next to the recording or its parent; "
            "objects are named by uid and have no mesh",
            UserWarning,
            stacklevel=3,
        )
    return out, notes
