"""The bundled samples' trajectories for one arm, one hand and one humanoid stay what they were.

Pinned before the architecture change that put the three embodiment kinds side by side in core (issue 19):
moving code must not change a single bit of them, and a solver change that does must say so here with the
reason. On the machine that wrote them they are reproduced bit for bit; the comparison allows 1e-9 (rad, m)
because a different CPU may round a BLAS sum differently. Boolean flags must match exactly.

Re-pinned: panda (issue 16 item 2), because the HOT3D reader now yields one frame per capture time (34 frames,
not the files' 68 camera timestamps in pairs 90 us apart); and panda again (issue 16 item 4), because the arms now
smooth the gripper targets before IK (rwsdk.core.smoothing, a 0.4 s SE(3) Savitzky-Golay; here it moves them by at
most 0.2 mm / 3 mrad).
"""

from __future__ import annotations

import numpy as np
import pytest
from pinned_lib import CASES, PINNED, retarget_case

TOL = 1e-9


@pytest.mark.parametrize("case", CASES)
def test_pinned_trajectory(case: str) -> None:
    pinned = np.load(PINNED / f"{case}.npz")
    got = retarget_case(case)
    assert sorted(got) == sorted(pinned.files), f"{case}: trajectory fields changed"
    for name in pinned.files:
        want, have = pinned[name], got[name]
        assert have.shape == want.shape, f"{case}.{name}: shape {have.shape} != pinned {want.shape}"
        if want.dtype == bool:
            bad = np.flatnonzero(have.reshape(len(have), -1).any(axis=1) != want.reshape(len(want), -1).any(axis=1))
            assert np.array_equal(have, want), f"{case}.{name}: flags differ on frames {bad[:10].tolist()}"
        else:
            both_nan = np.isnan(want) & np.isnan(have)
            diff = np.where(both_nan, 0.0, np.abs(have - want))
            assert not np.isnan(diff).any(), f"{case}.{name}: NaN where the pinned value is finite (or back)"
            assert diff.max(initial=0.0) <= TOL, f"{case}.{name}: max |diff| {diff.max():.3g} > {TOL}"
