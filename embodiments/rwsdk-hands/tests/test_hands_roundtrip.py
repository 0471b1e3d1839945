"""FK -> retarget -> FK over random joint configurations of every hand and side (error < 5 mm)."""

from __future__ import annotations

import numpy as np
import pytest

from rwsdk.core.demo import HOIDemo
from rwsdk.core.hand import HandTrack

from hands_testlib import HANDS, embodiment, synthetic_local


@pytest.mark.parametrize("name", HANDS)
def test_round_trip_random_configurations(name: str) -> None:
    emb = embodiment(name)
    lo, hi = emb.joint_limits()
    q = np.random.default_rng(6).uniform(lo, hi, size=(40, len(lo)))
    local = synthetic_local(emb, q)
    # through the public path: a HandTrack in the demo frame, the wrist frame estimated from the keypoints
    ts = np.arange(40) / 30.0
    demo = HOIDemo(timestamps=ts, hands=(HandTrack(emb.side, ts, local),), frame="world")
    traj = emb.retarget(
        demo,
        hand=emb.side,
        objective="position",
        max_iter=200,
        restart_error=0.002,
        temporal_weight=0.0,
        posture_weight=0.0,
        penetration=False,
    )
    err = np.linalg.norm(emb.points(traj.q)[:, emb.tip_indices] - emb.points(q)[:, emb.tip_indices], axis=-1)
    assert err.max() < 0.005, f"{name}: round-trip fingertip error {err.max():.4f} m"
    assert traj.metadata["hand_metrics"]["fingertip_err_max_m"] == pytest.approx(err.max(), abs=1e-9)
