"""The bundled samples' trajectories for one arm, one hand and one humanoid stay what they were.

Pinned before the architecture change that put the three embodiment kinds side by side in core (issue 19):
moving code must not change a single bit of them, and a solver change that does must say so here with the
reason. On the machine that wrote them they are reproduced bit for bit; the comparison allows 1e-9 (rad, m)
because a different CPU may round a BLAS sum differently. Boolean flags must match exactly.

Re-pinned: panda (issue 16 item 2), because the HOT3D reader now yields one frame per capture time (34 frames,
not the files' 68 camera timestamps in pairs 90 us apart); and panda again (issue 16 item 4), because the arms now
smooth the gripper targets before IK (rwsdk.core.smoothing, a 0.4 s SE(3) Savitzky-Golay; here it moves them by at
most 0.2 mm / 3 mrad).

Re-pinned: allegro-right and g1 (issue 19 item 3, one solver core), because their Levenberg-Marquardt steps are now
the solver core's exact box-constrained step (rwsdk.ik.lm_core.box_step) instead of their own limit rules. panda,
whose step already was that box QP, is not re-pinned: it agrees to 5.8e-11 rad (mean 3.9e-12), because the box QP
now keeps a bound whose multiplier is within rounding of zero (1e-12 |g|) instead of releasing it, the same
minimum to rounding. Measured against the previous pins on the machine that wrote them:
- allegro-right: the hand froze joints at a bound whose gradient pointed out and clipped the rest of the step; the
  exact step moves the converged q by at most 5.0e-5 rad (mean 3.1e-7 rad, inside the solver's flat directions:
  it stops on a relative cost decrease of 1e-10); fingertip error mean 7.870 mm before and after (equal to 1e-9 m),
  max 39.38 mm both, jitter equal to 3e-9 rad; 6.52 -> 6.41 iterations per frame; flags identical.
- g1: the humanoid clamped the joints that the unconstrained step pushed out of the box and re-solved the rest,
  never releasing one, which is not the box-constrained minimum. With the exact step, 410 of 994 frames move by
  more than 0.01 rad (median frame 5.5e-4 rad); the largest changes are the nearly unconstrained wrist rolls (up to
  1.7 rad) and, on about 200 frames, the shoulders (up to 1.07 rad), and floating_base_qz on 6 frames is the same
  rotation with the quaternion's other sign. The motion is better by every metric the embodiment reports: keypoint
  error mean 17.98 -> 17.33 mm (max 237.9 -> 231.0 mm), foot sliding 0.052 -> 0.029 mm per contact frame (max
  2.64 -> 2.49 mm), self-colliding frames 3 -> 0, converged frames 925 -> 933, jitter 134.0 -> 131.2 rad/s^2,
  5123 -> 4859 iterations; the deepest sole-corner penetration is 0.34 -> 0.63 mm (still under the 1 mm the
  solver's foot check allows).

Re-pinned: g1 again, same code: the pin above was written by a stale numba kernel (the humanoid kernels had
inlined the solver core's box_step before c0a447f made it damp H in place, and numba's per-file cache did not see
the change; rwsdk._numba_cache now keys the cache by every kernel's source). Compiled afresh, as on every clean
clone, 283 of 994 frames differ from frame 244 on (max 0.48 rad, right_wrist_roll_joint: a nearly unconstrained
direction, where one different rounding moves the warm-started solve), with the same quality: keypoint error mean
17.33 mm both, max 231.3 (was 231.0) mm, foot sliding 0.026 (was 0.029) mm per contact frame, jitter 132.4 (was
131.2) rad/s^2, 933 converged frames and 0 self-colliding frames both.

Re-pinned: g1 a third time, same code: a fresh-clone CI run of the tree failed this test again with that same
signature (g1.q max |diff| 0.482 rad, 283 frames from frame 244 on), and so did this checkout, with an empty
NUMBA_CACHE_DIR and with a warm one alike (those two runs equal bit for bit): the pin written above was not what
the code computes on this machine type (AMD EPYC). Written from an empty NUMBA_CACHE_DIR; keypoint error mean
17.37 mm (max 230.6), foot sliding 0.032 mm per contact frame (max 2.50 mm), jitter 131.3 rad/s^2, ground
penetration 0.68 mm, 933 converged frames, 0 self-colliding frames. The divergence at frame 244 is a nearly
unconstrained direction (right_wrist_roll_joint) where one rounding difference moves the warm-started solve; a CPU
that rounds differently there can fail this test with the same signature, which then says nothing about the code.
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
