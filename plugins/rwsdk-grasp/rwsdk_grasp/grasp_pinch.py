"""``grasp_state_pinch``: the hand is closed when the thumb and index tips come together.

Signal: pinch aperture a(t) = |thumb tip - index tip| / palm size (wrist to middle MCP), so it is
independent of hand size. Two-level hysteresis: a hold is entered where a < ``close_below``
(0.4) and kept while a < ``open_above`` (0.55); holds shorter than ``min_hold`` [s] are dropped
and open gaps shorter than ``min_gap`` [s] are filled (both 0.2 s by default). Used when no object
track is near the hand.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rwsdk.core import HOIDemo
from rwsdk.errors import ValidationError
from rwsdk_grasp._inputs import check_options, hand_of, usable
from rwsdk_grasp.features import pinch_aperture
from rwsdk_grasp.state import GraspState, finish
from rwsdk_grasp.temporal import two_level_hysteresis

OPTIONS = ("side", "close_below", "open_above", "min_hold", "min_gap", "ramp_frames")


class GraspStatePinch:
    """Entry point ``grasp_state_pinch``: ``estimate(demo, side="right", **options) -> GraspState``."""

    name = "grasp_state_pinch"
    capabilities = frozenset({"demo_input"})  # estimate(demo): rwsdk.plugins.protocols.Estimator

    def estimate(self, demo: HOIDemo, side: str = "right", **options: Any) -> GraspState:
        check_options(self.name, options, OPTIONS)
        hand = hand_of(demo, side, self.name)
        lo, hi = float(options.get("close_below", 0.4)), float(options.get("open_above", 0.55))
        if not (0 < lo <= hi):
            raise ValidationError("grasp_state_pinch thresholds", "0 < close_below <= open_above", f"{lo}, {hi}")
        ok = usable(hand)
        a = np.where(ok, pinch_aperture(np.where(ok[:, None, None], hand.keypoints, np.nan)), np.nan)
        with np.errstate(invalid="ignore"):
            closed = two_level_hysteresis(ok & (a < lo), ok & (a < hi))
        timing = (float(options.get("min_hold", 0.2)), float(options.get("min_gap", 0.2)), int(options.get("ramp_frames", 3)))
        return finish(closed, demo.fps, *timing, side, None, "pinch", a)
