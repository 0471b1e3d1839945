"""``grasp_segments`` of a report: the fully closed runs of the gripper command, in trajectory frames."""

from __future__ import annotations

import numpy as np
import pytest

from rwsdk.errors import ValidationError
from rwsdk.metrics import grasp_segments, source_segments


def test_holds_are_the_fully_closed_runs_and_ramps_do_not_count():
    g = np.array([0, 0.25, 0.5, 0.75, 1, 1, 1, 0.75, 0.5, 0, 1, 1, 0.999])
    assert grasp_segments(g) == [[4, 7], [10, 12]]
    assert grasp_segments(np.ones(3)) == [[0, 3]]
    assert grasp_segments(np.zeros(5)) == [] and grasp_segments(None) == []


def test_retimed_segments_map_to_source_times():
    source_time = np.linspace(0.0, 1.0, 11)
    assert source_segments([[2, 5]], source_time, 11) == [[0.2, 0.4]]
    assert source_segments([[2, 5]], None, 11) is None
    with pytest.raises(ValidationError, match="source_time"):
        source_segments([[2, 5]], source_time, 12)
