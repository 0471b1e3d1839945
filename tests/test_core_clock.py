"""The clock policy in the core (rwsdk.core.clock.check_clock), as readers outside rwsdk-readers use it: exact
frame-number clocks, the numbers the errors print, and that rwsdk-readers' old private name is the same function.
The merged-streams, duplicate, jitter and rate cases on the real HOT3D timestamps are in
plugins/rwsdk-readers/tests/test_clock_policy.py."""

from __future__ import annotations

import numpy as np
import pytest

from rwsdk.core.clock import MAX_RATE_HZ, MIN_STEP_FRACTION, check_clock
from rwsdk.errors import FileFormatError


def test_a_subsampled_frame_number_clock_passes_only_with_exact_steps() -> None:
    t = np.array([0, 1, 2, 40, 80, 81]) / 30.0  # kept images of a 30 Hz video: steps 1, 38 and 40 frames
    with pytest.raises(FileFormatError, match=r"irregular clock, frame 0 and frame 1 are 33\.33 ms apart"):
        check_clock("scene_gt.json", t)
    line = check_clock("scene_gt.json", t, exact_steps=True)
    assert line.startswith("clock: 6 frames, nominal step 1267 ms") and "steps of whole frames" in line
    with pytest.raises(FileFormatError, match="duplicate"):  # the other rules still apply
        check_clock("scene_gt.json", np.r_[t[:3], t[2:]], exact_steps=True)
    with pytest.raises(FileFormatError, match="above 1000 Hz"):
        check_clock("scene_gt.json", np.arange(5) / (2 * MAX_RATE_HZ), exact_steps=True)


def test_errors_print_plain_numbers_and_the_labels_given() -> None:
    with pytest.raises(FileFormatError, match=r"line 3 and line 4 are backwards \(0\.2 then 0\.1 s\), 1 non-increasing"):
        check_clock("traj.txt", np.array([0.0, 0.1, 0.2, 0.1]), label=lambda i: f"line {i + 1}")
    with pytest.raises(FileFormatError, match=r"frame 1 is nan \(not finite\), 1 such; fix it"):
        check_clock("traj.txt", np.array([0.0, np.nan, 0.2]), hint="fix it")


def test_the_irregular_bound_is_a_quarter_of_the_nominal_step() -> None:
    t = np.cumsum(np.r_[0.0, np.full(12, 0.1), 1.01 * MIN_STEP_FRACTION * 0.1, np.full(3, 0.1)])
    assert check_clock("x", t).startswith("clock: 17 frames, nominal step 100 ms")
    with pytest.raises(FileFormatError, match="irregular"):
        check_clock("x", np.cumsum(np.r_[0.0, np.full(12, 0.1), 0.99 * MIN_STEP_FRACTION * 0.1, np.full(3, 0.1)]))


def test_rwsdk_readers_uses_the_core_policy() -> None:
    common = pytest.importorskip("rwsdk_readers._common", reason="rwsdk-readers is not installed")
    assert common.check_clock is check_clock and common.MAX_RATE_HZ == MAX_RATE_HZ


def test_a_step_longer_than_an_hour_is_refused_and_an_hour_is_kept() -> None:
    from rwsdk.core.clock import MAX_STEP_S

    with pytest.raises(FileFormatError, match=r"frame 2 and frame 3 are 3600\.1 s apart .* concatenated \(1 of 11 steps\)"):
        check_clock("x", np.r_[0.0, 0.1, 0.2, 0.2 + MAX_STEP_S + 0.1, *(0.3 + MAX_STEP_S + np.arange(8) * 0.1)])
    line = check_clock("x", np.r_[np.arange(10) * 0.1, 0.9 + MAX_STEP_S + np.arange(10) * 0.1])
    assert "no step above 3600 s" in line
