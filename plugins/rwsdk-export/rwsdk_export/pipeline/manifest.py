"""The run manifest: an append-only JSON-lines log, fsync'ed per record, tolerant of a torn last line."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any


def append(path: Path, record: dict[str, Any]) -> None:
    """Append one record (one line) and fsync, so a kill -9 loses at most the line being written."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a", encoding="utf-8") as f:
        f.write(json.dumps(record, default=str) + "\n")
        f.flush()
        os.fsync(f.fileno())


def read(path: Path) -> list[dict[str, Any]]:
    """All complete records; a torn (unparseable) last line from a crash is ignored, any other bad line raises."""
    from rwsdk.errors import FileFormatError

    if not path.exists():
        return []
    lines = path.read_text(encoding="utf-8").splitlines()
    out = []
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError as exc:
            if i == len(lines) - 1:
                break
            raise FileFormatError(path, f"line {i + 1}: {exc}") from exc
    return out
