"""Strict numeric CSV tables with a header line, for the CSV-based readers.

Every problem is a :class:`rwsdk.errors.FileFormatError` naming the file, the 1-based line and,
where it applies, the column: a missing or empty header, a row with the wrong number of fields
(a truncated last line included), a field that is not a number, duplicate column names.
"""

from __future__ import annotations

import csv
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import FileFormatError
from rwsdk.io.input_files import regular_file


@dataclass(frozen=True, eq=False)
class NumericTable:
    """A CSV file read as floats.

    Attributes:
        path: the file.
        header: the C column names, in file order.
        values: (N, C) float64, one row per data line (``nan`` / ``inf`` spelled out in the file
            arrive as such; the caller decides where they are allowed).
        lines: (N,) 1-based line number of each data row in the file, for error messages.
    """

    path: Path
    header: tuple[str, ...]
    values: NDArray[np.float64]
    lines: NDArray[np.int64]

    def has(self, name: str) -> bool:
        return name in self.header

    def col(self, name: str) -> NDArray[np.float64]:
        """(N,) values of one column; FileFormatError naming the column when it is absent."""
        if name not in self.header:
            raise FileFormatError(self.path, f"missing column {name!r} in the header (line 1)")
        return self.values[:, self.header.index(name)]

    def cols(self, names: Sequence[str]) -> NDArray[np.float64]:
        """(N, len(names)) values of several columns, in the order asked."""
        return np.stack([self.col(n) for n in names], axis=-1) if names else np.zeros((len(self.values), 0))

    def require_finite(self, names: Iterable[str], rows: NDArray[np.bool_] | None = None) -> None:
        """Raise naming the first line and column holding NaN / inf among ``names`` (on ``rows``)."""
        names = list(names)
        block = self.cols(names)
        bad = ~np.isfinite(block)
        if rows is not None:
            bad &= rows[:, None]
        if bad.any():
            r, c = (int(i) for i in np.argwhere(bad)[0])
            raise FileFormatError(
                self.path, f"line {int(self.lines[r])}, column {names[c]!r}: expected a finite number, got {block[r, c]!r}"
            )


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_numeric_csv(path: str | Path, required: Sequence[str] = ()) -> NumericTable:
    """Read a comma-separated file whose first line is a header and every other line numbers.

    Blank lines (a trailing newline included) are skipped. ``required`` columns must be in the
    header. Raises :class:`FileFormatError` (with line and column) for anything else.
    """
    path = Path(path)
    regular_file(path)  # a FIFO / device inside a recording folder is never opened
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise FileFormatError(path, f"cannot read as a UTF-8 CSV file: {exc}") from None
    numbered = [(i + 1, [f.strip() for f in r]) for i, r in enumerate(rows) if any(f.strip() for f in r)]
    if not numbered:
        raise FileFormatError(path, "empty file: expected a header line and data rows")
    head_line, header = numbered[0]
    if all(_is_number(f) for f in header if f):
        raise FileFormatError(path, f"missing header: line {head_line} holds numbers, expected column names")
    if any(not f for f in header):
        raise FileFormatError(path, f"line {head_line}: empty column name at column {header.index('') + 1}")
    dup = sorted({n for n in header if header.count(n) > 1})
    if dup:
        raise FileFormatError(path, f"line {head_line}: duplicate column names {dup}")
    missing = [n for n in required if n not in header]
    if missing:
        raise FileFormatError(path, f"missing column(s) {missing} in the header (line {head_line})")
    body = numbered[1:]
    if not body:
        raise FileFormatError(path, "no data rows after the header")
    n_cols = len(header)
    values = np.empty((len(body), n_cols))
    for k, (line, fields) in enumerate(body):
        if len(fields) != n_cols:
            what = "truncated line" if len(fields) < n_cols else "too many fields"
            raise FileFormatError(path, f"line {line}: {what}: {len(fields)} fields, the header has {n_cols}")
        try:
            values[k] = [float(f) for f in fields]
        except ValueError:
            c = next(j for j, f in enumerate(fields) if not _is_number(f))
            raise FileFormatError(path, f"line {line}, column {header[c]!r}: expected a number, got {fields[c]!r}") from None
    return NumericTable(path, tuple(header), values, np.array([ln for ln, _ in body], dtype=np.int64))


def header_of(path: str | Path, max_bytes: int = 65536) -> tuple[str, ...] | None:
    """Column names of the first line of a text file, or None if it is not readable text (cheap)."""
    if not Path(path).is_file():  # a FIFO would block the sniff
        return None
    try:
        with Path(path).open("rb") as fh:
            first = fh.readline(max_bytes)
        text = first.decode("utf-8").strip()
    except (OSError, UnicodeDecodeError):
        return None
    return tuple(f.strip() for f in text.split(",")) if text else None
