"""Small helpers shared by the readers: option checking, licence lookup for provenance, and the clock policy
(:func:`rwsdk.core.clock.check_clock`, re-exported)."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

from rwsdk.core.clock import MAX_RATE_HZ, MIN_STEP_FRACTION, NOMINAL_STEP_PERCENTILE, check_clock
from rwsdk.errors import ValidationError

__all__ = [  # the clock policy moved to the core (rwsdk.core.clock); its names stay importable from here
    "MAX_RATE_HZ", "MIN_STEP_FRACTION", "NOMINAL_STEP_PERCENTILE", "check_clock", "check_options", "license_beside",
]  # fmt: skip

_LICENSE_NAMES = ("LICENSE", "LICENSE.txt", "LICENSE.md", "LICENCE", "COPYING")


def check_options(reader: str, options: dict[str, Any], allowed: Iterable[str]) -> None:
    """Raise a ValidationError naming any option the reader does not know (never ignore it)."""
    allowed = tuple(allowed)
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise ValidationError(f"{reader} reader options", "only " + (", ".join(allowed) or "no options"), f"unknown {unknown}")


def license_beside(path: str | Path, given: str | None = None) -> str:
    """The licence to record: ``given`` if the caller passed one, else the title line of a LICENSE
    file next to ``path`` (or inside it, for a directory), else ``"unknown"``.

    Dataset files carry no licence field; a LICENSE file shipped beside them is the best evidence.
    """
    if given:
        return str(given)
    path = Path(path)
    folder = path if path.is_dir() else path.parent
    candidates = [folder / n for n in _LICENSE_NAMES] + sorted(folder.glob("LICENSE*"))
    for lic in candidates:
        try:
            if not lic.is_file():
                continue
            with lic.open(encoding="utf-8", errors="replace") as fh:
                for line in fh:
                    if line.strip():
                        return f"{line.strip()} (from {lic.name} beside the input)"
        except OSError:
            continue
    return "unknown (no LICENSE file beside the input; pass license=...)"
