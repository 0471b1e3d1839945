"""embodiment_swap: one demo, every installed arm, each trajectory replayed."""

from __future__ import annotations

import numpy as np
import pytest

import rwsdk
from rwsdk.errors import ValidationError
from rwsdk.retargeting import expand_embodiments

EXPECTED_REPLAY_FAILURES = {
    "xarm7": "object dropped during a hold segment (moved > 0.03 m from the TCP)",
}
"""Arms whose swapped trajectory of the seed-2 demo fails its MuJoCo replay, with the reason measured (strict: an arm
that starts or stops failing fails the test; update this table with the new measurement and say why)."""


def test_swap_to_every_arm():
    demo = rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=2))[0]
    trajs = rwsdk.get_plugin("augmenter", "embodiment_swap").augment(demo)
    arms = expand_embodiments(["all-arms"])
    assert len(arms) == 7, arms
    failed = trajs[0].metadata["embodiment_swap_failures"] if trajs else {}
    assert failed == {}, failed  # every arm retargets the demo
    assert sorted(t.embodiment for t in trajs) == sorted(arms)
    sim = rwsdk.get_plugin("simulator", "mujoco")
    replay_failures = {}
    for tr in trajs:
        assert tr.num_frames == demo.num_frames and np.isfinite(tr.q).all()
        rep = sim.replay(rwsdk.get_embodiment(tr.embodiment), tr, demo)
        if not rep.success:
            replay_failures[tr.embodiment] = rep.reason
    assert sorted(replay_failures) == sorted(EXPECTED_REPLAY_FAILURES), replay_failures
    for arm, reason in EXPECTED_REPLAY_FAILURES.items():
        assert replay_failures[arm].startswith(reason.split(" (")[0]), (arm, replay_failures[arm])


def test_swap_checks():
    with pytest.raises(ValidationError, match="canonical"):
        rwsdk.get_plugin("augmenter", "embodiment_swap").augment(rwsdk.generate_pick_and_place(seed=0))


def test_swap_takes_canonical_actions():
    demo = rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=0))[0]
    actions = rwsdk.canonical_actions(demo)
    (tr,) = rwsdk.get_plugin("augmenter", "embodiment_swap").augment(actions, embodiments=["panda"])
    (ref,) = rwsdk.get_plugin("augmenter", "embodiment_swap").augment(demo, embodiments=["panda"])
    assert tr.embodiment == "panda" and np.array_equal(tr.q, ref.q)  # the same as from the demo
