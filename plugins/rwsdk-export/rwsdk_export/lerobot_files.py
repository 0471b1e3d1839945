"""Size-based file rollover of a LeRobot v3 dataset (data parquet, per-camera MP4, ``meta/episodes`` parquet).

LeRobot's writer appends episodes to the current file of each kind and starts the next one when the current
file plus the new episode reaches the configured size in MB (``data_files_size_in_mb`` = 100,
``video_files_size_in_mb`` = 200); file indices run from 0 to ``chunks_size - 1`` inside a chunk, then the
chunk index advances. Here the next file starts when the new episode would make the current one exceed the
limit. Parquet sizes are estimated as LeRobot's first v3 writer did: from the in-memory Arrow size of the rows
(``Table.nbytes``, about the uncompressed parquet size). Video sizes are the bytes of each episode's encoded
segment. An episode is never split: one larger than the limit gets a file of its own. 1 MB = 2**20 bytes, as
in LeRobot.
"""

from __future__ import annotations

from collections.abc import Sequence

from rwsdk.errors import ValidationError

MB = 1024**2


def check_size_mb(value: object, field: str) -> float:
    """A positive file size limit [MB], returned as given (int or float); ValidationError otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
        raise ValidationError(field, "a positive size in MB", repr(value))
    return value


def check_chunks_size(value: object, field: str) -> int:
    """A positive number of files per chunk; ValidationError otherwise."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValidationError(field, "an integer >= 1 (files per chunk)", repr(value))
    return value


def next_file(chunk: int, file: int, chunks_size: int) -> tuple[int, int]:
    """The (chunk, file) index after ``(chunk, file)``: the file index wraps to 0 after ``chunks_size - 1``."""
    return (chunk + 1, 0) if file == chunks_size - 1 else (chunk, file + 1)


def assign_files(sizes: Sequence[int], limit_mb: float, chunks_size: int) -> list[tuple[int, int]]:
    """(chunk, file) of each item, in order, greedily filling files up to ``limit_mb``.

    Args:
        sizes: (N,) size of each item (episode) [bytes].
        limit_mb: a file holds items while their total stays at most ``limit_mb`` [MB]; the next item starts a
            new file when adding it would exceed the limit (an item alone may exceed it).
        chunks_size: files per chunk.

    Returns:
        (N,) ``(chunk_index, file_index)`` per item, non-decreasing.
    """
    out: list[tuple[int, int]] = []
    where, used = (0, 0), 0
    for s in sizes:
        if used > 0 and used + s > limit_mb * MB:
            where, used = next_file(*where, chunks_size), 0
        out.append(where)
        used += s
    return out


def groups(where: Sequence[tuple[int, int]]) -> dict[tuple[int, int], list[int]]:
    """Item indices per (chunk, file), in order."""
    out: dict[tuple[int, int], list[int]] = {}
    for i, w in enumerate(where):
        out.setdefault(w, []).append(i)
    return out
