"""Runs of True in a (T,) mask: the one helper behind hold, contact, grasp and valid-frame segments."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def true_runs(mask: ArrayLike) -> list[tuple[int, int]]:
    """Maximal ``[start, end)`` frame intervals where ``mask`` (T,) is true, in order; [] for an empty mask."""
    m = np.concatenate([[0], np.asarray(mask, bool).astype(np.int8).ravel(), [0]])
    edges = np.flatnonzero(np.diff(m))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]
