"""Strict parsers for the HOT3D recording files (JSON lines, CSV, JSON).

Every problem is a :class:`rwsdk.errors.FileFormatError` naming the file and the 1-based line:
invalid JSON (a truncated line), a missing key, a row with the wrong number of fields, a value that
is not a number, NaN / inf, a quaternion off unit norm by more than :data:`QUAT_NORM_TOL`.
Quaternions are read in the files' (w, x, y, z) order; those within tolerance are renormalised and
counted so the reader can say so.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Final

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import FileFormatError
from rwsdk.io import input_files

QUAT_NORM_TOL: Final = 1e-3
"""Max | |q| - 1 | accepted (and renormalised); beyond it a quaternion is refused."""
POSE_CSV_COLUMNS: Final = (
    "object_uid",
    "timestamp[ns]",
    "t_wo_x[m]",
    "t_wo_y[m]",
    "t_wo_z[m]",
    "q_wo_w",
    "q_wo_x",
    "q_wo_y",
    "q_wo_z",
)
MASK_CSV_COLUMNS: Final = ("timestamp[ns]", "stream_id", "mask")
HAND_IDS: Final = ("0", "1")


@dataclass
class QuatStats:
    """How many quaternions were off unit norm by more than 1e-9, and the largest | |q| - 1 | seen."""

    renormalised: int = 0
    max_deviation: float = 0.0


def read_json(path: Path) -> object:
    """A whole JSON file; FileFormatError for a missing or non-regular file (a FIFO, /dev/zero: never read), one
    over :data:`MAX_JSON_BYTES`, invalid JSON (with its line) or nesting deeper than rwsdk's JSON limit."""
    return input_files.read_json(path, MAX_JSON_BYTES)


def _finite(path: Path, line: int, what: str, values: object, n: int) -> list[float]:
    """``values`` as n finite floats, else FileFormatError at ``line``."""
    if not isinstance(values, list) or len(values) != n:
        got = f"{len(values)} values" if isinstance(values, list) else type(values).__name__
        raise FileFormatError(path, f"line {line}: {what} must be a list of {n} numbers, got {got}")
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
        raise FileFormatError(path, f"line {line}: {what} holds a value that is not a number: {values}")
    out = [float(v) for v in values]
    if not all(math.isfinite(v) for v in out):
        raise FileFormatError(path, f"line {line}: {what} holds NaN or inf")
    return out


def unit_quaternion(path: Path, line: int, q: list[float], stats: QuatStats) -> list[float]:
    """Divide a (w, x, y, z) quaternion by its norm when within :data:`QUAT_NORM_TOL` of 1, else refuse."""
    norm = math.sqrt(sum(v * v for v in q))
    dev = abs(norm - 1.0)
    if dev > QUAT_NORM_TOL:
        raise FileFormatError(
            path, f"line {line}: quaternion (w, x, y, z) has norm {norm:.6f}, expected 1 within {QUAT_NORM_TOL}"
        )
    if dev > 1e-9:
        stats.renormalised += 1
    stats.max_deviation = max(stats.max_deviation, dev)
    return [v / norm for v in q]


def _timestamp(path: Path, line: int, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int | str):
        raise FileFormatError(path, f"line {line}: timestamp must be an integer number of nanoseconds, got {value!r}")
    try:
        ns = int(value)
    except ValueError:
        raise FileFormatError(path, f"line {line}: timestamp must be an integer number of nanoseconds, got {value!r}") from None
    if not 0 <= ns < 2**63:
        raise FileFormatError(path, f"line {line}: timestamp {value!r} ns is outside 0 .. 2**63 - 1 (int64 nanoseconds)")
    return ns


@dataclass
class HandSamples:
    """One hand id's samples in a UmeTrack pose file, N = number of lines holding this hand."""

    rows: list[int] = field(default_factory=list)  # index into HandStream.timestamps_ns
    t: list[list[float]] = field(default_factory=list)  # [m]
    q: list[list[float]] = field(default_factory=list)  # (w, x, y, z)
    angles: list[list[float]] = field(default_factory=list)  # [rad]
    confidence: list[float] = field(default_factory=list)


@dataclass
class HandStream:
    """A parsed ``umetrack_hand_pose_trajectory.jsonl``: one timestamp per line."""

    timestamps_ns: list[int]
    lines: list[int]
    hands: dict[str, HandSamples]
    quats: QuatStats


def read_umetrack_jsonl(path: Path, num_joints: int) -> HandStream:
    """Parse UmeTrack hand poses; blank lines are skipped, a hand absent on a line is absent."""
    stream = HandStream([], [], {h: HandSamples() for h in HAND_IDS}, QuatStats())
    input_files.regular_file(path)  # a FIFO / device is never opened
    try:
        fh = path.open(encoding="utf-8")
    except FileNotFoundError:
        raise FileFormatError(path, "no such file") from None
    with fh:
        for line_no, text in enumerate(fh, start=1):
            if not text.strip():
                continue
            try:
                rec = input_files.loads_json(text, path, line=line_no)
            except FileFormatError as exc:
                raise FileFormatError(path, f"{exc.detail}, truncated line?") from None
            if not isinstance(rec, dict) or "timestamp_ns" not in rec or not isinstance(rec.get("hand_poses"), dict):
                raise FileFormatError(path, f"line {line_no}: expected an object with 'timestamp_ns' and 'hand_poses'")
            row = len(stream.timestamps_ns)
            stream.timestamps_ns.append(_timestamp(path, line_no, rec["timestamp_ns"]))
            stream.lines.append(line_no)
            for hid, pose in rec["hand_poses"].items():
                if hid not in HAND_IDS:
                    raise FileFormatError(path, f"line {line_no}: hand id {hid!r}, expected '0' (left) or '1' (right)")
                try:
                    wrist = pose["wrist_xform"]
                    t, q, angles = wrist["t_xyz"], wrist["q_wxyz"], pose["joint_angles"]
                    conf = pose.get("hand_confidence", 1.0)
                except (KeyError, TypeError) as exc:
                    raise FileFormatError(path, f"line {line_no}: hand {hid} lacks {exc}") from None
                samples = stream.hands[hid]
                samples.rows.append(row)
                samples.t.append(_finite(path, line_no, f"hand {hid} wrist_xform.t_xyz", t, 3))
                q4 = _finite(path, line_no, f"hand {hid} wrist_xform.q_wxyz", q, 4)
                samples.q.append(unit_quaternion(path, line_no, q4, stream.quats))
                samples.angles.append(_finite(path, line_no, f"hand {hid} joint_angles", angles, num_joints))
                (c,) = _finite(path, line_no, f"hand {hid} hand_confidence", [conf], 1)
                if not 0.0 <= c <= 1.0:
                    raise FileFormatError(path, f"line {line_no}: hand {hid} hand_confidence {c} outside [0, 1]")
                samples.confidence.append(c)
    return stream


def _csv_rows(path: Path, columns: tuple[str, ...]) -> list[tuple[int, list[str]]]:
    """Data rows with their 1-based line numbers, after an exact header check."""
    input_files.regular_file(path)  # a FIFO / device is never opened
    try:
        fh = path.open(encoding="utf-8", newline="")
    except FileNotFoundError:
        raise FileFormatError(path, "no such file") from None
    with fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None or tuple(h.strip() for h in header) != columns:
            raise FileFormatError(path, f"line 1: header {header}, expected {list(columns)}")
        rows = []
        for row in reader:
            if not row:
                continue
            if len(row) != len(columns):
                raise FileFormatError(
                    path, f"line {reader.line_num}: {len(row)} fields, expected {len(columns)} ({', '.join(columns)})"
                )
            rows.append((reader.line_num, row))
    return rows


MAX_JSON_BYTES = 256 * 2**20
"""Largest JSON file [bytes] (metadata, hand profile) the HOT3D reader loads (256 MiB)."""

UID_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,127}$")
"""An object uid (HOT3D's are decimal numbers; a uid names a mesh file, so it is never a path)."""


@dataclass
class PoseTrack:
    """Samples of one id in a HOT3D pose CSV (``dynamic_objects.csv``, ``headset_trajectory.csv``)."""

    timestamps_ns: list[int] = field(default_factory=list)
    t: list[list[float]] = field(default_factory=list)  # [m]
    q: list[list[float]] = field(default_factory=list)  # (w, x, y, z), unit
    lines: list[int] = field(default_factory=list)


def read_pose_csv(path: Path, stats: QuatStats) -> dict[str, PoseTrack]:
    """uid -> its samples, in file order (``t_wo`` [m] and ``q_wo`` (w, x, y, z): object to world)."""
    tracks: dict[str, PoseTrack] = {}
    for line, row in _csv_rows(path, POSE_CSV_COLUMNS):
        uid = row[0].strip()
        if not uid:
            raise FileFormatError(path, f"line {line}: empty object_uid")
        if not UID_RE.match(uid):  # it names <library>/<uid>.glb: never a path (../../x/evil)
            raise FileFormatError(path, f"line {line}: object_uid {uid[:80]!r} is not a HOT3D uid (letters, digits, _ . -)")
        ts = _timestamp(path, line, row[1].strip())
        try:
            vals = [float(v) for v in row[2:]]
        except ValueError:
            raise FileFormatError(path, f"line {line}: a pose field is not a number: {row[2:]}") from None
        if not all(math.isfinite(v) for v in vals):
            raise FileFormatError(path, f"line {line}: pose holds NaN or inf")
        track = tracks.setdefault(uid, PoseTrack())
        track.timestamps_ns.append(ts)
        track.t.append(vals[:3])
        track.q.append(unit_quaternion(path, line, vals[3:], stats))
        track.lines.append(line)
    return tracks


def read_mask_csv(path: Path) -> dict[int, bool]:
    """timestamp [ns] -> mask, AND over the camera streams that share the timestamp."""
    out: dict[int, bool] = {}
    for line, row in _csv_rows(path, MASK_CSV_COLUMNS):
        value = row[2].strip()
        if value not in ("True", "False"):
            raise FileFormatError(path, f"line {line}: mask {value!r}, expected True or False")
        ts = _timestamp(path, line, row[0].strip())
        out[ts] = out.get(ts, True) and value == "True"
    return out


def as_arrays(samples: PoseTrack | HandSamples) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(N, 3) translations [m] and (N, 4) unit quaternions (w, x, y, z) of parsed samples."""
    return np.asarray(samples.t, dtype=float).reshape(-1, 3), np.asarray(samples.q, dtype=float).reshape(-1, 4)
