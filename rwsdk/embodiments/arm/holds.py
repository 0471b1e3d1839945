"""Which frame an invalid frame holds: the previous valid one (the first valid one before any)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def hold_indices(valid: NDArray[np.bool_]) -> NDArray[np.int64]:
    """(T,) index of the last valid frame at or before each frame; frames before the first valid frame
    take the first valid frame. All zeros when no frame is valid.

    Example: valid = [F, T, F, F, T] -> [1, 1, 1, 1, 4].
    """
    valid = np.asarray(valid, dtype=bool)
    idx = np.where(valid, np.arange(len(valid)), -1)
    idx = np.maximum.accumulate(idx) if len(idx) else idx.astype(np.int64)
    if valid.any():
        idx[idx < 0] = int(np.flatnonzero(valid)[0])
    else:
        idx[:] = 0
    return idx.astype(np.int64)
