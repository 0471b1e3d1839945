"""embodiment_swap: one demo, every installed arm, each trajectory replayed."""

from __future__ import annotations

import numpy as np
import pytest

import rwsdk
from rwsdk.errors import ValidationError
from rwsdk.retargeting import expand_embodiments


def test_swap_to_every_arm():
    demo = rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=2))[0]
    trajs = rwsdk.get_plugin("augmenter", "embodiment_swap").augment(demo)
    arms = expand_embodiments(["all-arms"])
    failed = trajs[0].metadata["embodiment_swap_failures"] if trajs else {}
    assert sorted([t.embodiment for t in trajs] + list(failed)) == sorted(arms)
    assert len(trajs) >= 3, failed
    sim = rwsdk.get_plugin("simulator", "mujoco")
    ok = 0
    for tr in trajs:
        assert tr.num_frames == demo.num_frames and np.isfinite(tr.q).all()
        ok += bool(sim.replay(rwsdk.get_embodiment(tr.embodiment), tr, demo).success)
    assert ok >= len(trajs) - 1, f"{ok} of {len(trajs)} arms replayed"


def test_swap_checks():
    with pytest.raises(ValidationError, match="canonical"):
        rwsdk.get_plugin("augmenter", "embodiment_swap").augment(rwsdk.generate_pick_and_place(seed=0))
