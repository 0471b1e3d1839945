"""rwsdk.core.runs.true_runs against an independent reference (itertools.groupby)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from rwsdk.core.runs import true_runs


def _reference(mask: list[bool]) -> list[tuple[int, int]]:
    out, k = [], 0
    for value, group in itertools.groupby(mask):
        n = len(list(group))
        if value:
            out.append((k, k + n))
        k += n
    return out


@pytest.mark.parametrize("seed", range(20))
def test_true_runs_match_groupby(seed: int) -> None:
    mask = (np.random.default_rng(seed).random(int(seed * 7 % 40)) < 0.5).tolist()
    assert true_runs(mask) == _reference(mask)


def test_edges() -> None:
    assert true_runs([]) == []
    assert true_runs([True, True]) == [(0, 2)]
    assert true_runs([False, True, False, True]) == [(1, 2), (3, 4)]
