"""Parse a BVH file (HIERARCHY + MOTION) into plain arrays, with line numbers in every error.

Grammar read::

    HIERARCHY
    ROOT <name> { OFFSET x y z  CHANNELS n <ch>...  (JOINT <name> {...} | End Site { OFFSET x y z })* }
    MOTION
    Frames: N
    Frame Time: dt
    N lines of sum(n) numbers

Any number of ROOTs, any channel order per joint (position channels included, on any joint),
braces on their own line or not, CRLF or LF line ends. Names may contain spaces (the rest of the
line up to ``{``). Joints are listed depth-first, so a parent always precedes its children.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import FileFormatError
from rwsdk.io.input_files import regular_file

CHANNEL_NAMES = ("Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation")
_CHANNELS_LOWER = {c.lower(): c for c in CHANNEL_NAMES}


@dataclass(frozen=True, eq=False)
class BvhFile:
    """What a BVH file holds, in the file's own units and axes.

    Attributes:
        names: J joint names (ROOT and JOINT entries, depth-first).
        parents: J parent indices, -1 for a root.
        offsets: (J, 3) OFFSET of each joint from its parent [file units].
        channels: per joint, its channel names in file order (e.g. ``("Zrotation", "Yrotation", "Xrotation")``).
        end_sites: (parent joint index, (3,) offset) of each ``End Site``.
        motion: (T, C) channel values per frame, C = total channels, in joint order [file units, deg].
        frame_time: seconds per frame.
        motion_line: 1-based line of the first motion row.
    """

    names: tuple[str, ...]
    parents: tuple[int, ...]
    offsets: NDArray[np.float64]
    channels: tuple[tuple[str, ...], ...]
    end_sites: tuple[tuple[int, NDArray[np.float64]], ...]
    motion: NDArray[np.float64]
    frame_time: float
    motion_line: int

    def channel_slices(self) -> list[slice]:
        """Per joint, the columns of :attr:`motion` holding its channels."""
        out, start = [], 0
        for ch in self.channels:
            out.append(slice(start, start + len(ch)))
            start += len(ch)
        return out


class _Tokens:
    """Whitespace tokens of the hierarchy with their 1-based line numbers."""

    def __init__(self, path: Path, lines: list[str], first_line: int):
        self.path = path
        self.items = [
            (tok, n + first_line) for n, line in enumerate(lines) for tok in line.replace("{", " { ").replace("}", " } ").split()
        ]
        self.i = 0

    def peek(self) -> tuple[str, int]:
        if self.i >= len(self.items):
            last = self.items[-1][1] if self.items else 1
            raise FileFormatError(self.path, f"line {last}: unexpected end of HIERARCHY (missing '}}' or MOTION)")
        return self.items[self.i]

    def next(self) -> tuple[str, int]:
        tok = self.peek()
        self.i += 1
        return tok

    def expect(self, word: str) -> int:
        tok, line = self.next()
        if tok != word:
            raise FileFormatError(self.path, f"line {line}: expected {word!r}, got {tok!r}")
        return line

    def floats(self, n: int, what: str) -> NDArray[np.float64]:
        vals = []
        for _ in range(n):
            tok, line = self.next()
            try:
                vals.append(float(tok))
            except ValueError:
                raise FileFormatError(self.path, f"line {line}: {what}: expected a number, got {tok!r}") from None
        arr = np.array(vals)
        if not np.isfinite(arr).all():
            raise FileFormatError(self.path, f"line {line}: {what}: expected finite numbers, got {vals}")
        return arr


MAX_DEPTH = 256
"""Deepest joint nesting accepted (a human skeleton is about 10 deep; the parser recurses per level)."""
MAX_BVH_BYTES = 1 * 2**30
"""Largest BVH file [bytes] read (1 GiB)."""


class _Hierarchy:
    def __init__(self, tokens: _Tokens):
        self.t = tokens
        self.names: list[str] = []
        self.parents: list[int] = []
        self.offsets: list[NDArray[np.float64]] = []
        self.channels: list[tuple[str, ...]] = []
        self.end_sites: list[tuple[int, NDArray[np.float64]]] = []

    def joint(self, parent: int, depth: int = 0) -> None:
        kw_line = self.t.items[self.t.i - 1][1]
        if depth > MAX_DEPTH:
            raise FileFormatError(self.t.path, f"line {kw_line}: the hierarchy nests deeper than {MAX_DEPTH} joints")
        name_parts = []
        while self.t.peek()[0] != "{" and self.t.peek()[1] == kw_line:
            name_parts.append(self.t.next()[0])
        name = " ".join(name_parts)
        if not name:
            raise FileFormatError(self.t.path, f"line {kw_line}: joint without a name")
        if name in self.names:
            raise FileFormatError(self.t.path, f"line {kw_line}: duplicate joint name {name!r}")
        self.t.expect("{")
        index = len(self.names)
        self.names.append(name)
        self.parents.append(parent)
        self.t.expect("OFFSET")
        self.offsets.append(self.t.floats(3, f"OFFSET of {name!r}"))
        line = self.t.expect("CHANNELS")
        count = self.t.floats(1, f"CHANNELS count of {name!r}")[0]
        if count != int(count) or not 0 <= count <= 6:
            raise FileFormatError(self.t.path, f"line {line}: CHANNELS of {name!r}: expected a count 0..6, got {count}")
        chans = []
        for _ in range(int(count)):
            tok, ln = self.t.next()
            if tok.lower() not in _CHANNELS_LOWER:
                raise FileFormatError(
                    self.t.path,
                    f"line {ln}: CHANNELS of {name!r}: unknown channel {tok!r} (expected one of {', '.join(CHANNEL_NAMES)})",
                )
            chans.append(_CHANNELS_LOWER[tok.lower()])
        if len(set(chans)) != len(chans):
            raise FileFormatError(self.t.path, f"line {line}: CHANNELS of {name!r}: repeated channel in {chans}")
        self.channels.append(tuple(chans))
        while True:
            tok, ln = self.t.next()
            if tok == "}":
                return
            if tok == "JOINT":
                self.joint(index, depth + 1)
            elif tok == "End":
                self.t.expect("Site")
                self.t.expect("{")
                self.t.expect("OFFSET")
                self.end_sites.append((index, self.t.floats(3, f"End Site OFFSET under {name!r}")))
                self.t.expect("}")
            else:
                raise FileFormatError(self.t.path, f"line {ln}: expected JOINT, End Site or '}}' inside {name!r}, got {tok!r}")


def _motion_header(path: Path, lines: list[str], start: int) -> tuple[int, float, int]:
    """Frames count, frame time and index of the first data line, from the lines after MOTION."""
    rest = [(i, ln.strip()) for i, ln in enumerate(lines[start:], start) if ln.strip()]
    if len(rest) < 2:
        raise FileFormatError(path, f"line {start}: MOTION needs 'Frames:' and 'Frame Time:' lines")
    (i_f, frames_line), (i_t, time_line) = rest[0], rest[1]
    if not frames_line.lower().startswith("frames:"):
        raise FileFormatError(path, f"line {i_f + 1}: expected 'Frames: N', got {frames_line[:40]!r}")
    if not time_line.lower().startswith("frame time:"):
        raise FileFormatError(path, f"line {i_t + 1}: expected 'Frame Time: dt', got {time_line[:40]!r}")
    try:
        n = int(frames_line.split(":", 1)[1])
        dt = float(time_line.split(":", 1)[1])
    except ValueError:
        raise FileFormatError(path, f"lines {i_f + 1}-{i_t + 1}: cannot read the frame count / frame time") from None
    if n < 1 or not (np.isfinite(dt) and dt > 0):
        raise FileFormatError(path, f"lines {i_f + 1}-{i_t + 1}: expected Frames >= 1 and Frame Time > 0, got {n} and {dt}")
    return n, dt, i_t + 1


def parse_bvh(path: str | Path) -> BvhFile:
    """Read and check a whole BVH file. Raises FileFormatError with the line (and column) at fault."""
    path = Path(path)
    size = regular_file(path)  # a FIFO / device is never opened
    if size > MAX_BVH_BYTES:
        raise FileFormatError(path, f"{size} bytes, over the BVH reader's limit of {MAX_BVH_BYTES} bytes")
    try:
        text = path.read_text(encoding="utf-8", errors="strict")
    except (OSError, UnicodeDecodeError) as exc:
        raise FileFormatError(path, f"cannot read as UTF-8 text: {exc}") from None
    lines = text.splitlines()
    idx = [i for i, ln in enumerate(lines) if ln.strip() == "MOTION"]
    if not lines or lines[0].strip() != "HIERARCHY":
        raise FileFormatError(path, "line 1: expected 'HIERARCHY' (not a BVH file)")
    if not idx:
        raise FileFormatError(path, "no 'MOTION' line (truncated file?)")
    tokens = _Tokens(path, lines[1 : idx[0]], first_line=2)
    h = _Hierarchy(tokens)
    while tokens.i < len(tokens.items):
        tok, ln = tokens.next()
        if tok != "ROOT":
            raise FileFormatError(path, f"line {ln}: expected ROOT, got {tok!r}")
        h.joint(-1)
    if not h.names:
        raise FileFormatError(path, "HIERARCHY has no ROOT joint")
    n, dt, first = _motion_header(path, lines, idx[0] + 1)
    rows = [(i + 1, ln.split()) for i, ln in enumerate(lines[first:], first) if ln.strip()]
    n_ch = sum(len(c) for c in h.channels)
    for ln, fields in rows:
        if len(fields) != n_ch:
            raise FileFormatError(path, f"line {ln}: {len(fields)} values, the hierarchy declares {n_ch} channels")
    if len(rows) != n:
        last = rows[-1][0] if rows else first
        raise FileFormatError(
            path,
            f"line {last}: 'Frames: {n}' declared, {len(rows)} motion lines found"
            + (" (truncated file?)" if len(rows) < n else ""),
        )
    motion = _motion_values(path, rows, n_ch, h)
    return BvhFile(
        tuple(h.names),
        tuple(h.parents),
        np.array(h.offsets).reshape(-1, 3),
        tuple(h.channels),
        tuple(h.end_sites),
        motion,
        dt,
        rows[0][0],
    )


def _motion_values(path: Path, rows: list[tuple[int, list[str]]], n_ch: int, h: _Hierarchy) -> NDArray[np.float64]:
    """(T, C) floats; a bad or non-finite value is reported with its line, joint and channel."""
    labels = [f"{name}.{c}" for name, chans in zip(h.names, h.channels) for c in chans]
    try:
        motion = np.array([f for _, fields in rows for f in fields], dtype=float).reshape(len(rows), n_ch)
    except ValueError:
        for ln, fields in rows:
            for c, f in enumerate(fields):
                try:
                    float(f)
                except ValueError:
                    raise FileFormatError(path, f"line {ln}, value {c + 1} ({labels[c]}): expected a number, got {f!r}") from None
        raise
    bad = ~np.isfinite(motion)
    if bad.any():
        r, c = (int(i) for i in np.argwhere(bad)[0])
        raise FileFormatError(
            path, f"line {rows[r][0]}, value {c + 1} ({labels[c]}): expected a finite number, got {motion[r, c]!r}"
        )
    return motion
