"""The clock policy: timestamps that mean what they say (docs/readers/timestamps.md).

Every reader checks the clock it builds with :func:`check_clock` before making a demo: a duplicate or backwards
timestamp, two streams merged into one clock (pairs of samples microseconds apart), or a unit mistake (a rate
above 1 kHz) is refused with a :class:`rwsdk.errors.FileFormatError` naming the file and the frames; an accepted
clock is described by one line for the demo's ``provenance["conversions"]``. A :class:`rwsdk.HOIDemo` built in code
is only checked for strictly increasing timestamps (:func:`rwsdk.core.validation.check_timestamps`).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Final

import numpy as np
from numpy.typing import ArrayLike

from rwsdk.errors import FileFormatError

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
MAX_STEP_S: Final = 3600.0
"""Longest step between two frames of one take [s]: a pause of more than an hour inside one capture is a corrupt
timestamp (a garbage value in one row) or takes concatenated, and resampling across it would allocate frames for
the whole gap."""


def check_clock(
    path: str | Path, t: ArrayLike, *, label: Callable[[int], str] | None = None, hint: str = "", exact_steps: bool = False
) -> str:  # fmt: skip
    """The timestamp policy of every reader (rwsdk-readers, rwsdk-adapters, yours): refuse a clock whose steps do
    not mean what they say.

    Refused, with a :class:`rwsdk.errors.FileFormatError` naming ``path`` and the first frames concerned
    (and how many frames are concerned in all):

    - a timestamp that is not finite;
    - a duplicate or backwards timestamp (a step <= 0);
    - a strongly irregular step: one below :data:`MIN_STEP_FRACTION` (25 %) of the nominal step, the
      :data:`NOMINAL_STEP_PERCENTILE` (75th) percentile of the steps (e.g. two cameras' samples merged into
      one clock: pairs a few microseconds apart, then the frame period); not with ``exact_steps``;
    - an implied frame rate (1 / nominal step) above :data:`MAX_RATE_HZ` (1 kHz);
    - a step longer than :data:`MAX_STEP_S` (one hour): a corrupt timestamp, not a pause.

    Long steps (dropped frames, pauses up to an hour) are real time and are kept. A reader that can fix a clock at the
    source (HOT3D groups the cameras' samples of one capture instant) does so before calling this, and
    records the conversion in the demo's provenance.

    Args:
        path: the file (or folder) the timestamps come from, named in the error.
        t: (T,) timestamps [s], in frame order.
        label: frame index -> how the error names it (default ``"frame i"``), e.g. a line of the file.
        hint: appended to the error: what the user can do.
        exact_steps: the timestamps are frame numbers over a frame rate (BOP's ``im_id / fps``): every step is
            whole frames of real time, so a short step among long ones is a subsampled image set, not merged
            streams; the irregular-step rule is skipped (the others apply).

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
            f"timestamps: {name(i)} and {name(i + 1)} are {what} ({float(t[i])!r} then {float(t[i + 1])!r} s), "
            f"{back.size} non-increasing steps in all{tail}",
        )
    long = np.flatnonzero(dt > MAX_STEP_S)
    if long.size:
        i = int(long[0])
        raise FileFormatError(
            path,
            f"timestamps: {name(i)} and {name(i + 1)} are {float(dt[i]):.6g} s apart ({float(t[i])!r} then "
            f"{float(t[i + 1])!r} s), longer than {MAX_STEP_S:g} s: a corrupt timestamp or takes concatenated "
            f"({long.size} of {dt.size} steps){tail}",
        )
    nominal = float(np.percentile(dt, NOMINAL_STEP_PERCENTILE, method="lower"))  # a step of the clock, never a blend
    short = np.flatnonzero(dt < MIN_STEP_FRACTION * nominal) if not exact_steps else np.zeros(0, int)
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
        f"no duplicate, "
        + f"no step above {MAX_STEP_S:g} s, "
        + ("steps of whole frames" if exact_steps else f"no step below {MIN_STEP_FRACTION:.0%} of the nominal")
        + f", rate <= {MAX_RATE_HZ:g} Hz"
    )
