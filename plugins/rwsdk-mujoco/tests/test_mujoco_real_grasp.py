"""Physical replay of the real TACO grasp (issue 16 item 5) and the follow-the-human success criterion.

The full table (seven arms, TACO and HOT3D) is produced by benchmarks/replay_real.py (docs/simulation.md, "Real
captures"); here six arms (so100's 5-DoF retarget is the slowest and is left to the benchmark).
"""

from __future__ import annotations

import functools
import warnings
from pathlib import Path

import numpy as np
import pytest
from rwsdk_mujoco.follow import LIFT_MIN, follow_checks, hold_runs

import rwsdk
from rwsdk.plugins.registry import get_plugin

TACO = Path(__file__).parents[2] / "rwsdk-readers" / "tests" / "data" / "hoi_taco" / "taco_20231104_010.npz"


def _poses(z: np.ndarray) -> np.ndarray:
    P = np.tile(np.eye(4), (len(z), 1, 1))
    P[:, 2, 3] = z
    return P


def test_hold_runs_are_inclusive_runs_of_the_mask():
    assert hold_runs(np.array([0, 1, 1, 0, 1, 0, 0, 1], bool)) == [(1, 2), (4, 4), (7, 7)]
    assert hold_runs(np.zeros(4, bool)) == []


def test_follow_rejects_an_object_left_on_the_table_while_the_human_carried_it():
    human = _poses(np.r_[np.zeros(5), np.linspace(0, 0.2, 10), np.linspace(0.2, 0, 10), np.zeros(5)])
    source, hold = np.arange(30), np.r_[np.zeros(5), np.ones(20), np.zeros(5)].astype(bool)
    left = follow_checks(_poses(np.zeros(30)), human, source, hold, 0.03, 0.3, 0.5)
    assert len(left) == 1 and left[0].reason.startswith("not lifted while held")
    assert left[0].human_lift == pytest.approx(0.2) and left[0].sim_lift == 0.0
    carried = follow_checks(human.copy(), human, source, hold, 0.03, 0.3, 0.5)
    assert carried[0].reason == "" and carried[0].pos_error == 0.0


def test_follow_bounds_the_pose_at_the_end_of_the_hold():
    human = _poses(np.zeros(10))
    sim = human.copy()
    sim[-1, :3, :3] = [[1, 0, 0], [0, np.cos(0.4), -np.sin(0.4)], [0, np.sin(0.4), np.cos(0.4)]]
    hold = np.ones(10, bool)
    assert follow_checks(sim, human, np.arange(10), hold, 0.03, None, 0.5)[0].reason == ""  # rotation reported only
    turned = follow_checks(sim, human, np.arange(10), hold, 0.03, 0.3, 0.5)[0]
    assert turned.rot_error == pytest.approx(0.4) and turned.reason.startswith("off the human's object")
    pushed = _poses(np.full(10, LIFT_MIN / 2))  # a push along the table is not a carry: no lift asked
    assert follow_checks(pushed, _poses(np.r_[np.zeros(9), LIFT_MIN / 2]), np.arange(10), hold, 0.03, None, 0.5)[0].reason == ""


@pytest.mark.skipif(not TACO.exists(), reason="the bundled TACO take (rwsdk-readers test data) is not in this checkout")
def test_taco_replay_on_panda_is_judged_by_whether_the_roller_followed_the_hand():
    """Measured 2026-12-24: the retargeted panda closes beside the roller's handle (the TCP is 1-2 cm outside the
    mesh), the roller stays on the table (or is dragged and slips out: "dropped"), and it ends within 3 cm of where
    the human set it down: the final-pose check alone passed this replay; the follow criterion fails it."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # robowheel_grasp's palm-normal flip note on this take
        demo = rwsdk.canonicalize(rwsdk.load_demo(TACO))[0]
        emb = rwsdk.get_embodiment("panda")
        traj = rwsdk.retarget(demo, emb, retime=True)
    rep = get_plugin("simulator", "mujoco").replay(emb, traj, demo, mode="physics", hold_rot_tol=0.3)
    assert rep.mode == "physics" and rep.object == "roller"
    assert len(rep.holds) == 1
    hold = rep.holds[0]
    assert hold["human_lift"] > 0.15  # the human carried the roller ~0.19 m up during the hold
    assert not rep.success
    assert hold["reason"].startswith("not lifted while held") and hold["sim_lift"] < 0.5 * hold["human_lift"]
    assert rep.object_pos_error < rep.tolerances["pos_tol"]  # what the final-pose check alone would have accepted


@functools.cache
def _site_trajectory(arm: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # robowheel_grasp's palm-normal flip note on this take
        demo = rwsdk.canonicalize(rwsdk.load_demo(TACO))[0]
        emb = rwsdk.get_embodiment(arm)
        return demo, emb, rwsdk.retarget(demo, emb, retime=True, estimator_options={"grasp_site": True})


@pytest.mark.skipif(not TACO.exists(), reason="the bundled TACO take (rwsdk-readers test data) is not in this checkout")
@pytest.mark.parametrize("arm", ["ur5e", "iiwa7", "panda", "kinova_gen3", "sawyer", "xarm7"])
def test_taco_replay_with_the_mesh_grasp_site_follows_the_human(arm):
    """With robowheel_grasp's grasp_site the gripper closes across the roller's handle where the hand holds it, and
    the roller, a free body from its mesh (no weld), follows the human's: lifted by at least half the human's 0.186 m
    while held, within 3 cm and 0.3 rad of it at the end of the hold, no drop, set down within 3 cm. The replay sets
    it down in closed loop (rwsdk_mujoco.setdown: the roller as it sits in the jaws goes where the plan put it, the
    TCP stops at the touch-down). Measured 2026-12-24 (benchmarks/replay_real.py, 7 of 7 arms): end of hold / final
    ur5e 0.4 / 0.6 cm, iiwa7 0.4 / 0.4, panda 1.2 / 1.2, kinova_gen3 0.8 / 1.1 (open loop: final 5.0 cm, it rocked
    flat off its edge), sawyer 0.4 / 0.8 (open loop: pressed 3 cm through the jaws), xarm7 0.5 / 0.9 (the grasp
    site's 0.3 s close lead keeps it in the jaws at lift-off)."""
    demo, emb, traj = _site_trajectory(arm)
    (site,) = traj.metadata["grasp"]["grasp_site"]  # what the estimator chose is in the trajectory's metadata
    assert site["reason"] == "" and site["local_width_m"] < 0.03  # across the 2.3-2.7 cm handle, not its 10 cm width
    rep = get_plugin("simulator", "mujoco").replay(emb, traj, demo, mode="physics", hold_rot_tol=0.3)
    assert rep.mode == "physics" and rep.object == "roller" and len(rep.holds) == 1
    hold = rep.holds[0]
    assert hold["reason"] == "", hold
    assert hold["sim_lift"] >= 0.5 * hold["human_lift"] and hold["human_lift"] > 0.15
    assert hold["pos_error"] <= 0.03 and hold["rot_error"] <= 0.3
    assert not rep.dropped and rep.success, rep.reason
    (sd,) = rep.setdown  # the closed-loop set-down ran and the roller touched the table before the fingers opened
    assert sd["reason"] == "" and 0 <= sd["touch_frame"] <= sd["release_frame"], sd


@pytest.mark.skipif(not TACO.exists(), reason="the bundled TACO take (rwsdk-readers test data) is not in this checkout")
@pytest.mark.parametrize("arm", ["sawyer", "kinova_gen3"])
def test_taco_open_loop_set_down_is_what_failed(arm):
    """The same trajectories with the set-down played as planned (``setdown_speed=0``) fail at the set-down, as they
    did before the closed loop: the roller turned ~0.25 rad in the jaws comes down on an edge (sawyer: pressed on
    until it slid > 3 cm in the jaws; kinova_gen3: released on its edge, it rocks flat 5 cm from the human's)."""
    demo, emb, traj = _site_trajectory(arm)
    sim = get_plugin("simulator", "mujoco")
    rep = sim.replay(emb, traj, demo, mode="physics", hold_rot_tol=0.3, setdown_speed=0.0)
    assert not rep.success and rep.setdown == ()
    assert rep.holds[0]["sim_lift"] >= 0.5 * rep.holds[0]["human_lift"]  # it was carried: the failure is the set-down
    assert rep.dropped or rep.object_pos_error > rep.tolerances["pos_tol"], rep.reason
