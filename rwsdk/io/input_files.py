"""Checks on input files from strangers, made before anything is read or allocated (issue 22, reliability).

- :func:`regular_file`: a path to read must be a regular file. A FIFO blocks ``open`` forever, ``/dev/zero``
  reads until memory runs out; neither is ever opened.
- :func:`check_array_file`: a ``.npy`` header, or each member's header in a ``.npz``, claims a shape and dtype;
  a claim over the reader's limit (:data:`MAX_ARRAY_BYTES` unless the reader documents its own) or over the
  bytes actually stored is refused before numpy allocates it (a 5 KB file claiming (1e12, 21, 3) is 458 TiB).
- :func:`read_json`: a JSON file of bounded size whose nesting cannot exhaust the stack.

Each refusal is a :class:`~rwsdk.errors.FileFormatError` naming the file and the limit.
"""

from __future__ import annotations

import json
import math
import os
import stat
import tokenize
import zipfile
import zlib
from pathlib import Path
from typing import IO, Any

import numpy as np

from rwsdk.errors import FileFormatError

MAX_ARRAY_BYTES = 4 * 2**30
"""Default limit [bytes] of one array a reader loads from a ``.npy`` / ``.npz`` (4 GiB)."""
MAX_TEXT_BYTES = 1 * 2**30
"""Default limit [bytes] of one text file (JSON, CSV) a reader loads (1 GiB)."""
MAX_JSON_DEPTH = 200
"""Deepest nesting of JSON arrays / objects a reader accepts (Python's parser recurses per level)."""

ZIP_MAGIC = b"PK\x03\x04"
ARRAY_ERRORS = (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error, SyntaxError, tokenize.TokenError,
                NotImplementedError, RuntimeError, MemoryError, KeyError)  # fmt: skip
"""What numpy / zipfile raise on a damaged or hostile file (converted to FileFormatError by the readers): numpy's
header parser raises SyntaxError / TokenError, zipfile RuntimeError for an encrypted member and
NotImplementedError for an unknown compression; RecursionError is a RuntimeError."""


def regular_file(path: str | Path) -> int:
    """Size [bytes] of ``path`` if it is a regular file (symlinks followed), else :class:`FileFormatError`."""
    path = Path(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise FileFormatError(path, "no such file") from None
    except OSError as exc:
        raise FileFormatError(path, f"cannot be read: {exc.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        kind = "a directory" if stat.S_ISDIR(st.st_mode) else "a FIFO, device or socket"
        raise FileFormatError(path, f"not a regular file ({kind}; such an input is never read)")
    return st.st_size


def check_input_path(path: str | Path) -> None:
    """An input a reader may open: a folder or a regular file (never a FIFO or device, which could block or never end)."""
    path = Path(path)
    if path.is_dir():
        return
    if not path.exists() and not path.is_symlink():
        raise FileFormatError(path, "no such file or directory")
    regular_file(path)


def _claim(fh: IO[bytes], path: Path, what: str) -> tuple[int, int]:
    """(claimed data bytes, header bytes) of the ``.npy`` stream ``fh`` (at its start), from its header only."""
    try:
        version = np.lib.format.read_magic(fh)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
        elif version in ((2, 0), (3, 0)):
            shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
        else:
            raise FileFormatError(path, f"{what}: unsupported .npy version {version}")
    except FileFormatError:
        raise
    except ARRAY_ERRORS as exc:
        raise FileFormatError(path, f"{what}: cannot read the .npy header ({type(exc).__name__}: {exc})") from None
    if dtype.hasobject:
        raise FileFormatError(path, f"{what}: dtype {dtype} holds Python objects (pickles are never loaded)")
    if any(not isinstance(n, int) or n < 0 for n in shape):
        raise FileFormatError(path, f"{what}: bad shape {shape}")
    return math.prod(shape) * dtype.itemsize, fh.tell()


def _refuse_claim(path: Path, what: str, claimed: int, stored: int, limit: int) -> None:
    if claimed > limit:
        raise FileFormatError(path, f"{what}: the header claims {claimed} bytes, over this reader's limit of {limit} bytes")
    if claimed > stored:
        raise FileFormatError(path, f"{what}: the header claims {claimed} bytes but the file holds {stored} (truncated?)")


def check_array_file(path: str | Path, max_bytes: int = MAX_ARRAY_BYTES) -> None:
    """Refuse ``path`` (a ``.npy`` or ``.npz``) unless it is a regular file whose every array header claims at most
    ``max_bytes`` and no more than is stored. Reads headers only (and the zip directory).

    Raises:
        FileFormatError: not a regular file, damaged, or a claim over the limit / over the stored bytes.
    """
    path = Path(path)
    size = regular_file(path)
    with path.open("rb") as fh:
        magic = fh.read(4)
        fh.seek(0)
        if magic != ZIP_MAGIC:
            claimed, head = _claim(fh, path, "array")
            _refuse_claim(path, "array", claimed, size - head, max_bytes)
            return
    try:
        with zipfile.ZipFile(path) as z:
            total = 0
            for info in z.infolist():
                what = f"member {info.filename!r}"
                if info.file_size > max_bytes + 4096:
                    raise FileFormatError(path, f"{what}: {info.file_size} bytes uncompressed, over the limit of {max_bytes}")
                total += info.file_size
                if total > 4 * max_bytes:
                    raise FileFormatError(path, f"the members add up to over {4 * max_bytes} bytes uncompressed")
                with z.open(info) as member:
                    claimed, head = _claim(member, path, what)  # type: ignore[arg-type]
                _refuse_claim(path, what, claimed, info.file_size - head, max_bytes)
    except FileFormatError:
        raise
    except ARRAY_ERRORS as exc:
        raise FileFormatError(path, f"cannot read as .npz ({type(exc).__name__}: {exc})") from None


def _depth(text: str) -> int:
    """Deepest bracket nesting of JSON ``text`` outside strings (a linear scan, no recursion)."""
    depth = deepest = 0
    in_str = escape = False
    for ch in text:
        if in_str:
            if escape:
                escape = False
            elif ch == "\\":
                escape = True
            elif ch == '"':
                in_str = False
        elif ch == '"':
            in_str = True
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    return deepest


def loads_json(text: str, path: Path, what: str = "JSON", line: int | None = None) -> Any:
    """``json.loads`` with nesting bounded by :data:`MAX_JSON_DEPTH` and every error a :class:`FileFormatError`
    (``line``: the line of a JSON-lines file ``text`` is, named in the message instead of the line inside it)."""
    where = f"line {line}: " if line is not None else ""
    if _depth(text) > MAX_JSON_DEPTH:
        raise FileFormatError(path, f"{where}{what} nests deeper than {MAX_JSON_DEPTH} levels")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise FileFormatError(path, f"{where or f'line {exc.lineno}: '}invalid {what} ({exc.msg})") from None
    except (RecursionError, ValueError) as exc:
        raise FileFormatError(path, f"{where}invalid {what} ({type(exc).__name__}: {exc})") from None


def read_text(path: str | Path, max_bytes: int = MAX_TEXT_BYTES) -> str:
    """A whole UTF-8 text file of at most ``max_bytes`` (a regular file)."""
    path = Path(path)
    size = regular_file(path)
    if size > max_bytes:
        raise FileFormatError(path, f"{size} bytes, over this reader's limit of {max_bytes} bytes")
    try:
        return path.read_bytes()[: max_bytes + 1].decode("utf-8")
    except UnicodeDecodeError as exc:
        raise FileFormatError(path, f"not UTF-8 text: {exc}") from None
    except OSError as exc:
        raise FileFormatError(path, f"cannot be read: {exc.strerror}") from None


def read_json(path: str | Path, max_bytes: int = MAX_TEXT_BYTES) -> Any:
    """A whole JSON file: regular, at most ``max_bytes``, nesting at most :data:`MAX_JSON_DEPTH`."""
    return loads_json(read_text(path, max_bytes), Path(path))
