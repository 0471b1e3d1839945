"""Temporal filters shared by the estimators: class hysteresis, run cleaning, closure ramps.

All functions work on per-frame arrays over T frames and are offline (they may look ahead):
a switch is placed at the first frame of the run that confirms it, so filtering adds no lag.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

from rwsdk.core import Segment


def runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """Maximal ``[start, end)`` intervals where ``mask`` (T,) is True (:func:`rwsdk.core.runs.true_runs`)."""
    from rwsdk.core.runs import true_runs

    return true_runs(mask)


def hysteresis_labels(raw: NDArray[np.int64], valid: NDArray[np.bool_], k: int) -> NDArray[np.int64]:
    """Debounce per-frame class codes: a switch needs ``k`` consecutive valid frames of the new class.

    Args:
        raw: (T,) class codes (anything on invalid frames).
        valid: (T,) frames whose code counts; invalid frames take the current class.
        k: frames of agreement needed to switch (1: no filtering).

    Returns:
        (T,) codes. The first class is the majority of the first ``k`` valid frames; a confirmed
        switch starts at the first frame of the confirming run.
    """
    raw = np.asarray(raw, dtype=np.int64)
    idx = np.flatnonzero(valid)
    out = np.zeros(len(raw), dtype=np.int64)
    if len(idx) == 0:
        return out
    seq = raw[idx]
    head = seq[:k]
    state = int(np.bincount(head).argmax())
    smooth = np.empty_like(seq)
    i = 0
    while i < len(seq):
        if seq[i] != state and i + k <= len(seq) and np.all(seq[i : i + k] == seq[i]):
            state = int(seq[i])
        smooth[i] = state
        i += 1
    # carry the state over invalid frames (forward, and backward before the first valid one)
    pos = np.searchsorted(idx, np.arange(len(raw)), side="right") - 1
    out[:] = smooth[np.clip(pos, 0, None)]
    return out


def two_level_hysteresis(on: NDArray[np.bool_], stay: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """True inside every maximal ``stay`` run that contains at least one ``on`` frame.

    ``on`` (T,) is the strict entry condition, ``stay`` (T,) the looser one that keeps the state
    (``on`` implies ``stay``); this is Schmitt-trigger hysteresis applied offline in both directions.
    """
    stay = np.asarray(stay, bool) | np.asarray(on, bool)
    out = np.zeros(len(stay), bool)
    for a, b in runs(stay):
        if np.any(on[a:b]):
            out[a:b] = True
    return out


def clean_runs(mask: NDArray[np.bool_], min_on: int, min_gap: int) -> NDArray[np.bool_]:
    """Fill False gaps shorter than ``min_gap`` frames between True runs, then drop True runs
    shorter than ``min_on`` frames."""
    m = np.asarray(mask, bool).copy()
    r = runs(m)
    for (_, b0), (a1, _) in itertools.pairwise(r):
        if a1 - b0 < min_gap:
            m[b0:a1] = True
    for a, b in runs(m):
        if b - a < min_on:
            m[a:b] = False
    return m


def closure_from_state(closed: NDArray[np.bool_], ramp_frames: int) -> NDArray[np.float64]:
    """Closure (T,) in [0, 1]: 1 where ``closed``, linear ramps of ``ramp_frames`` frames before
    each hold (the gripper closes as the hand arrives) and after it (it opens as the hand leaves)."""
    closed = np.asarray(closed, bool)
    out = closed.astype(float)
    n = len(out)
    for a, b in runs(closed):
        for i in range(1, ramp_frames + 1):
            v = 1.0 - i / (ramp_frames + 1)
            if a - i >= 0:
                out[a - i] = max(out[a - i], v)
            if b - 1 + i < n:
                out[b - 1 + i] = max(out[b - 1 + i], v)
    return out


def state_segments(closed: NDArray[np.bool_], hand: str, obj: str | None) -> tuple[Segment, ...]:
    """``hold`` segments where ``closed`` (T,), ``open`` segments elsewhere, in time order."""
    closed = np.asarray(closed, bool)
    segs = [Segment("hold", a, b, hand, obj) for a, b in runs(closed)]
    segs += [Segment("open", a, b, hand, obj) for a, b in runs(~closed)]
    return tuple(sorted(segs, key=lambda s: s.start))
