"""Shared checks and atomic directory writes of the exporters."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from rwsdk.errors import ValidationError
from rwsdk.io.atomic import respect_umask
from rwsdk_export.episode import Episode


def check_episodes(episodes: Iterable[Any], who: str) -> list[Episode]:
    """A non-empty list of :class:`Episode` with unique ids; ValidationError naming the offending item."""
    eps = list(episodes)
    if not eps:
        raise ValidationError(f"{who}.episodes", "at least one Episode", "none")
    for i, ep in enumerate(eps):
        if not isinstance(ep, Episode):
            raise ValidationError(f"{who}.episodes[{i}]", "an rwsdk_export.Episode", type(ep).__name__)
    ids = [ep.episode_id for ep in eps]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise ValidationError(f"{who}.episodes", "unique episode ids", f"duplicates {dup}")
    return eps


def staging_dir(out: Path) -> Path:
    """A fresh temporary directory next to ``out`` (same filesystem, so the final rename is atomic)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    respect_umask(tmp, directory=True)  # mkdtemp makes 0o700 whatever the umask (issue 22)
    return tmp


def commit_dir(tmp: Path, out: Path, overwrite: bool) -> Path:
    """Move the finished staging directory to ``out``; an existing ``out`` is replaced only with ``overwrite``."""
    if out.exists():
        if not overwrite:
            shutil.rmtree(tmp, ignore_errors=True)
            raise ValidationError("export.out", "a path that does not exist (or overwrite=True)", str(out))
        old = out.with_name(f".{out.name}.old")
        shutil.rmtree(old, ignore_errors=True)
        os.replace(out, old)
        os.replace(tmp, out)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, out)
    return out
