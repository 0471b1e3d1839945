"""HOT3D capture instants ("framesets"): one frame per capture time, however many cameras saw it.

HOT3D gives its ground truth (hand poses, object poses, masks) at the exposure timestamp of every image
stream: on Aria the RGB camera (stream ``214-1``) and the two SLAM cameras (``1201-1``, ``1201-2``, which
share a timestamp), about 90 us apart, 30 times a second. The files list both times, so a plain union of
their timestamps has two frames per capture instant. HOT3D's own toolkit groups the streams' timestamps
into framesets within 1 ms; this module does the same: a frameset opens at a timestamp and holds every
timestamp less than :data:`FRAMESET_TOLERANCE_NS` after it, and its frame is stamped with that first
timestamp. A track keeps its first sample in each frameset; later ones (the same instant seen by another
camera) are dropped and counted.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np
from numpy.typing import NDArray

from rwsdk_readers.hot3d_files import HandSamples, HandStream, PoseTrack
from rwsdk_readers.hot3d_objects import sort_samples

FRAMESET_TOLERANCE_NS: Final = 1_000_000
"""Timestamps less than this [ns] after a frameset's first belong to it (HOT3D's frameset tolerance, 1 ms)."""


@dataclass(frozen=True)
class Framesets:
    """Capture instants of a recording.

    Attributes:
        times_ns: (M,) strictly increasing frame times [ns]: each frameset's first timestamp.
        members: (M,) how many distinct timestamps each frameset groups.
        tolerance_ns: the grouping tolerance [ns].
    """

    times_ns: NDArray[np.int64]
    members: NDArray[np.int64]
    tolerance_ns: int = FRAMESET_TOLERANCE_NS

    def index_of(self, ns: NDArray[np.int64]) -> NDArray[np.int64]:
        """(N,) the frameset each timestamp ``ns`` (N,) [ns] belongs to, -1 where none (off the timeline)."""
        ns = np.asarray(ns, dtype=np.int64).reshape(-1)
        k = np.searchsorted(self.times_ns, ns, side="right") - 1
        inside = (k >= 0) & (ns - self.times_ns[np.maximum(k, 0)] < self.tolerance_ns)
        return np.where(inside, k, -1)

    def first_samples(self, ns: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
        """For one track's samples at ``ns`` (N,) [ns], distinct, in any order: (frameset index (N,), -1 off the
        timeline; keep (N,), False for a sample that is not the earliest of its track in its frameset)."""
        ns = np.asarray(ns, dtype=np.int64).reshape(-1)
        k = self.index_of(ns)
        order = np.argsort(ns, kind="stable")
        ks = k[order]
        repeat = np.r_[False, (ks[1:] == ks[:-1]) & (ks[1:] >= 0)]
        keep = np.ones(len(ns), bool)
        keep[order[repeat]] = False
        return k, keep


def group(stamps_ns: NDArray[np.int64], tolerance_ns: int = FRAMESET_TOLERANCE_NS) -> Framesets:
    """The framesets of timestamps ``stamps_ns`` (N,) [ns], any order, repeats allowed (several streams)."""
    u = np.unique(np.asarray(stamps_ns, dtype=np.int64))
    starts: list[int] = []
    for i, ns in enumerate(u.tolist()):
        if not starts or ns - int(u[starts[-1]]) >= tolerance_ns:
            starts.append(i)
    first = np.asarray(starts, dtype=np.int64)
    members = np.diff(np.r_[first, len(u)]).astype(np.int64)
    return Framesets(u[first], members, int(tolerance_ns))


@dataclass
class Dropped:
    """Samples dropped as later views of an instant a track already has: count and largest offset [ns]
    after their frame's time."""

    count: int = 0
    spread_ns: int = 0

    def add(self, offsets_ns: NDArray[np.int64]) -> None:
        self.count += int(offsets_ns.size)
        self.spread_ns = max(self.spread_ns, int(offsets_ns.max(initial=0)))


def hands_on_framesets(stream: HandStream, fs: Framesets, dropped: Dropped) -> tuple[HandStream, NDArray[np.int64]]:
    """The hand stream with each hand's first sample per frameset kept, and its lines' frame times (L,) [ns]."""
    ns = np.asarray(stream.timestamps_ns, dtype=np.int64)
    k = fs.index_of(ns)  # every hand line is on the timeline: the hand stream is part of it
    hands = {}
    for hid, s in stream.hands.items():
        rows = np.asarray(s.rows, dtype=np.int64)
        _, keep = fs.first_samples(ns[rows]) if rows.size else (None, np.zeros(0, bool))
        dropped.add(ns[rows[~keep]] - fs.times_ns[k[rows[~keep]]])
        pick = np.flatnonzero(keep).tolist()
        hands[hid] = HandSamples(
            [s.rows[i] for i in pick], [s.t[i] for i in pick], [s.q[i] for i in pick],
            [s.angles[i] for i in pick], [s.confidence[i] for i in pick],
        )  # fmt: skip
    return dataclasses.replace(stream, hands=hands), fs.times_ns[k]


def objects_on_framesets(path: Path, tracks: dict[str, PoseTrack], fs: Framesets, dropped: Dropped) -> dict[str, PoseTrack]:
    """Each object's first sample per frameset kept (file order kept) and stamped with the frame's time; samples
    off the timeline keep their own timestamp (the objects' reader drops and counts them).

    Raises:
        FileFormatError: two samples of one uid at the same timestamp (lines named), checked before grouping.
    """
    out = {}
    for uid, track in tracks.items():
        sort_samples(path, uid, track)  # refuses exact duplicates
        ns = np.asarray(track.timestamps_ns, dtype=np.int64)
        k, keep = fs.first_samples(ns)
        dropped.add(ns[~keep] - fs.times_ns[k[~keep]])
        stamped = np.where(k >= 0, fs.times_ns[np.maximum(k, 0)], ns)
        pick = np.flatnonzero(keep).tolist()
        out[uid] = PoseTrack(
            [int(stamped[i]) for i in pick], [track.t[i] for i in pick], [track.q[i] for i in pick],
            [track.lines[i] for i in pick],
        )  # fmt: skip
    return out


def mask_on_framesets(mask: dict[int, bool], fs: Framesets) -> dict[int, bool]:
    """A HOT3D availability mask (timestamp [ns] -> bool) per frame time: the AND over the frameset's timestamps
    (every camera's view of the instant); timestamps off the timeline are left out."""
    out: dict[int, bool] = {}
    ns = np.fromiter(mask, dtype=np.int64, count=len(mask))
    for k, v in zip(fs.index_of(ns).tolist(), mask.values()):
        if k >= 0:
            key = int(fs.times_ns[k])
            out[key] = out.get(key, True) and v
    return out


def describe(fs: Framesets, what: str, dropped: Dropped) -> str:
    """The provenance line saying how the distinct timestamps of ``what`` became ``len(fs.times_ns)`` frames."""
    return (
        f"timeline: {int(fs.members.sum())} distinct timestamps of {what} grouped into {len(fs.times_ns)} capture "
        f"instants (framesets: a timestamp less than {fs.tolerance_ns / 1e6:g} ms after a frameset's first belongs "
        "to it, HOT3D's frameset tolerance: the cameras' exposures of one instant); each frame is stamped with its "
        f"frameset's first timestamp; {dropped.count} later samples of a track in the same frameset dropped "
        f"(at most {dropped.spread_ns / 1e3:.1f} us after the frame's time; no interpolation)"
    )
