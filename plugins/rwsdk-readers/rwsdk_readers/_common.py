"""Small helpers shared by the readers: option checking, the clock policy, licence lookup for provenance."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, Final

import numpy as np
from numpy.typing import ArrayLike

from rwsdk.errors import FileFormatError, ValidationError

MIN_STEP_FRACTION: Final = 0.25
"""A frame step below this fraction of the nominal step makes a clock strongly irregular (refused)."""
NOMINAL_STEP_PERCENTILE: Final = 75.0
"""The nominal frame step of a clock is this percentile of its steps (the lower of two neighbours, so always one
of the steps): the frame period, robust to up to a quarter of the steps being gaps (dropped frames) and to pairs
of near-simultaneous samples, which pull the median down to the short step (half the steps of a clock that
merges two streams are short)."""
MAX_RATE_HZ: Final = 1000.0
"""Largest frame rate a clock may imply (1 / nominal step) [Hz]; no hand-object capture runs faster, a faster
clock is streams merged or a unit mistake."""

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


def check_clock(
    path: str | Path, t: ArrayLike, *, label: Callable[[int], str] | None = None, hint: str = ""
) -> str:  # fmt: skip
    """The shared timestamp policy of every reader: refuse a clock whose steps do not mean what they say.

    Refused, with a :class:`rwsdk.errors.FileFormatError` naming ``path`` and the first frames concerned
    (and how many frames are concerned in all):

    - a timestamp that is not finite;
    - a duplicate or backwards timestamp (a step <= 0);
    - a strongly irregular step: one below :data:`MIN_STEP_FRACTION` (25 %) of the nominal step, the
      :data:`NOMINAL_STEP_PERCENTILE` (75th) percentile of the steps (e.g. two cameras' samples merged into
      one clock: pairs a few microseconds apart, then the frame period);
    - an implied frame rate (1 / nominal step) above :data:`MAX_RATE_HZ` (1 kHz).

    Long steps (dropped frames, pauses) are real time and are kept. A reader that can fix a clock at the
    source (HOT3D groups the cameras' samples of one capture instant) does so before calling this, and
    records the conversion in the demo's provenance.

    Args:
        path: the file (or folder) the timestamps come from, named in the error.
        t: (T,) timestamps [s], in frame order.
        label: frame index -> how the error names it (default ``"frame i"``), e.g. a line of the file.
        hint: appended to the error: what the user can do.

    Returns:
        A line for ``provenance["conversions"]`` describing the accepted clock (frames, nominal step and rate,
        step range).
    """
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    name = label or (lambda i: f"frame {i}")
    tail = f"; {hint}" if hint else ""
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise FileFormatError(path, f"timestamps: {name(int(bad[0]))} is {t[bad[0]]} (not finite), {bad.size} such{tail}")
    if len(t) < 2:
        return f"clock: {len(t)} frame, no step to check"
    dt = np.diff(t)
    back = np.flatnonzero(dt <= 0)
    if back.size:
        i = int(back[0])
        what = "duplicate" if dt[i] == 0 else "backwards"
        raise FileFormatError(
            path,
            f"timestamps: {name(i)} and {name(i + 1)} are {what} ({t[i]!r} then {t[i + 1]!r} s), "
            f"{back.size} non-increasing steps in all{tail}",
        )
    nominal = float(np.percentile(dt, NOMINAL_STEP_PERCENTILE, method="lower"))  # a step of the clock, never a blend
    short = np.flatnonzero(dt < MIN_STEP_FRACTION * nominal)
    if short.size:
        i = int(short[0])
        raise FileFormatError(
            path,
            f"timestamps: irregular clock, {name(i)} and {name(i + 1)} are {dt[i] * 1e3:.4g} ms apart, below "
            f"{MIN_STEP_FRACTION:.0%} of the nominal step {nominal * 1e3:.4g} ms ({short.size} of {dt.size} steps); "
            f"samples of several streams merged?{tail}",
        )
    if 1.0 / nominal > MAX_RATE_HZ:
        raise FileFormatError(
            path,
            f"timestamps: nominal step {nominal * 1e3:.4g} ms implies {1.0 / nominal:.6g} Hz, above {MAX_RATE_HZ:g} Hz "
            f"(frames {name(0)} .. {name(len(t) - 1)}); a unit mistake (us or ns read as s)?{tail}",
        )
    return (
        f"clock: {len(t)} frames, nominal step {nominal * 1e3:.4g} ms ({1.0 / nominal:.4g} Hz; the "
        f"{NOMINAL_STEP_PERCENTILE:g}th percentile), steps {dt.min() * 1e3:.4g}-{dt.max() * 1e3:.4g} ms; checked: "
        f"no duplicate, no step below {MIN_STEP_FRACTION:.0%} of the nominal, rate <= {MAX_RATE_HZ:g} Hz"
    )
