"""Real-data IK (issue 16 item 4): the six 6/7-DoF arms on the bundled HOT3D and TACO takes, right hand.

The target: >= 98 % of frames within 2 mm and 20 mrad of the gripper target (``traj.targets``: the grasp
estimator's gripper poses after the SE(3) filter, :mod:`rwsdk.core.smoothing`), 0 limit violations and
0 self-collisions, with the retimer on where velocity limits bind (its default factors grow up to what the
fastest interval asks for: Kinova Gen3 and Panda need about 9x locally on TACO). docs/embodiments/arms.md ("Real
captures") has the table. xArm7 reaches it through its symmetric gripper's half turn (``half_turn``), UR5e through
another IK branch at the anchor (``anchor_branch``): the one reached from home folds it onto itself.
"""

from __future__ import annotations

import functools
import json
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import rwsdk
from rwsdk.conventions import make_pose
from rwsdk.core.smoothing import PoseFilter, smooth_poses
from rwsdk.retargeting import report_for

from arms_helpers import embodiment

REPO = Path(__file__).resolve().parents[3]
TAKES = {
    "hot3d": REPO / "tests/data/hot3d/P0003_c701bd11",
    "taco": REPO / "plugins/rwsdk-readers/tests/data/hoi_taco/taco_20231104_010.npz",
}
SIX = ("panda", "iiwa7", "xarm7", "ur5e", "kinova_gen3", "sawyer")


@functools.cache
def demo(take: str) -> rwsdk.HOIDemo:
    with warnings.catch_warnings():  # TACO's mirrored MANO hand is noted by a UserWarning (the readers' tests check it)
        warnings.simplefilter("ignore", UserWarning)
        return rwsdk.load_demo(TAKES[take])


@functools.cache
def retimed(take: str, arm: str) -> rwsdk.RobotTrajectory:
    with warnings.catch_warnings():  # and the grasp estimator flips its palm normal on it, also with a UserWarning
        warnings.simplefilter("ignore", UserWarning)
        return rwsdk.retarget(demo(take), embodiment(arm), hand="right", retime=True)


@pytest.mark.parametrize("arm", SIX)
@pytest.mark.parametrize("take", TAKES)
def test_six_arms_meet_the_real_capture_target(take: str, arm: str) -> None:
    traj = retimed(take, arm)
    rep = report_for(embodiment(arm), traj)
    assert rep["frames_within_2mm_20mrad"] >= 0.98 * rep["frames"], rep
    assert rep["limit_violations"] == 0 and rep["self_collisions"] == 0, rep


@pytest.mark.parametrize("arm", SIX)
def test_taco_retiming_is_what_makes_the_frames_reach(arm: str) -> None:
    """The human moves faster than each arm's joints allow (up to 1.3 m/s, 10 rad/s): the retimer slows the take
    down, the trajectory's clock says so (more frames at the source period, source_time mapping each back), and
    more of the reachable frames converge than under the velocity limits at the source pace."""
    traj = retimed("taco", arm)
    info = traj.metadata["retime"]
    src = demo("taco").timestamps
    assert info["retimed"] and info["reached_after"] > info["reached_before"], info
    assert traj.num_frames > len(src) and info["stretch"] > 1.2, info
    np.testing.assert_allclose(np.diff(traj.timestamps), np.median(np.diff(src)), rtol=1e-6)
    st = np.asarray(traj.metadata["source_time"])
    assert st.shape == (traj.num_frames,) and np.all(np.diff(st) >= 0) and st[-1] <= src[-1] + 1e-9


@pytest.mark.parametrize("arm", ["kinova_gen3", "panda"])
def test_taco_stretch_grows_past_the_old_fixed_cap_where_the_arm_still_lags(arm: str) -> None:
    """Kinova Gen3's release flick and Panda's lift off the table need about 9x locally (the fixed cap of 4 left
    14 % and 6 % of the frames lagging): the rounds grow the factors there, up to the take's largest demand
    (scale_cap), and each frame's factor is recorded (time_scale)."""
    traj = retimed("taco", arm)
    info = traj.metadata["retime"]
    scale = np.asarray(traj.metadata["time_scale"])
    assert 4.0 < info["max_scale"] == scale.max() <= info["scale_cap"] and info["rounds"] >= 1, info
    assert info["reached_after"] == 1.0 and info["fps"] <= 240.0, info
    assert (scale[: traj.num_frames // 10] < info["max_scale"]).any()  # not one uniform slow-down


def test_ur5e_takes_another_ik_branch_where_the_one_from_home_folds_it_onto_itself() -> None:
    """From the home posture the UR5e reaches the TACO anchor elbow-up and then folds its upper arm onto wrist 1 at
    the approach (self-collision on every retimed solve); solved from the other collision-free branches at the
    anchor (anchor_alternatives), one keeps every frame reached and collision-free, continuously."""
    from rwsdk.embodiments.arm.anchored import anchor_alternatives

    ur5e, traj = embodiment("ur5e"), retimed("taco", "ur5e")
    assert traj.metadata["anchor_branch"] is not None and not traj.self_collision.any()
    a = int(traj.metadata["anchor_frame"])
    dq = np.abs(np.diff(traj.q[:, : ur5e.spec.dof], axis=0)).max(axis=0)
    assert (dq <= np.asarray(ur5e.model.velocity_limit) * np.diff(traj.timestamps).max() + 1e-9).all()  # no jump
    model = ur5e.model.with_base(np.asarray(traj.metadata["base_pose"])) if traj.metadata["base_yaw_rad"] else ur5e.model
    home = ur5e.ik_options(float(np.diff(traj.timestamps)[0]))
    branches = anchor_alternatives(model, traj.targets[a], ur5e.spec.home, "builtin", home)
    assert len(branches) >= 2 and not any(model.self_collision(q) for q in branches)
    assert all(np.abs((p - q + np.pi) % (2 * np.pi) - np.pi).max() > 0.5 for i, p in enumerate(branches) for q in branches[:i])
    d = [np.linalg.norm(q - ur5e.spec.home) for q in branches]
    assert d == sorted(d)


def test_half_turn_of_a_symmetric_gripper_runs_only_where_it_reaches_more() -> None:
    """xArm7 on TACO: 18 self-colliding frames at the approach / release; turned by pi about the approach axis (the
    same grasp for its two identical fingers) none. HOT3D reaches every frame, so it is never tried there."""
    taco = retimed("taco", "xarm7")
    assert taco.metadata["half_turn"] is True and embodiment("xarm7").spec.gripper.symmetric
    assert all(not retimed("hot3d", arm).metadata["half_turn"] for arm in SIX)
    assert not embodiment("so100").spec.gripper.symmetric  # a fixed + a moving jaw


def test_report_carries_the_filter_and_the_within_counts() -> None:
    traj = retimed("hot3d", "panda")
    rep = report_for(embodiment("panda"), traj)
    assert rep["filter"]["name"] == "savgol_se3" and rep["filter"]["window_s"] == PoseFilter().window_s
    assert rep["filter"]["window_frames"] == 13 and rep["filter"]["max_shift_m"] < 1e-3  # HOT3D's targets are smooth
    within = (traj.pos_residual < 2e-3) & (traj.rot_residual < 20e-3)
    assert rep["frames_within_2mm_20mrad"] == int(within.sum()) == rep["frames"]
    assert rep["frames_within_2mm"] == int((traj.pos_residual < 2e-3).sum())
    assert rep["frames_within_20mrad"] == int((traj.rot_residual < 20e-3).sum())
    off = rwsdk.retarget(demo("hot3d"), embodiment("panda"), hand="right", smoothing=False)
    assert report_for(embodiment("panda"), off)["filter"] == {"name": "none"}


def _sine_poses(t: np.ndarray, f: float, delay: float = 0.0) -> np.ndarray:
    s = np.sin(2 * np.pi * f * (t - delay))
    return make_pose(Rotation.from_rotvec(np.outer(0.5 * s, [0.0, 0.6, 0.8])).as_matrix(), np.outer(s, [0.1, 0.05, 0.02]))


def _lag_frames(x: np.ndarray, y: np.ndarray) -> float:
    """Frames by which y lags x: the cross-correlation peak, refined by a parabola."""
    c = np.correlate(y - y.mean(), x - x.mean(), "full")
    k = int(np.argmax(c))
    return k + 0.5 * (c[k - 1] - c[k + 1]) / (c[k - 1] - 2 * c[k] + c[k + 1]) - (len(x) - 1)


def test_filter_lag_is_zero_where_a_causal_average_lags_half_its_window() -> None:
    t = np.arange(300) / 30.0
    P, valid, mid = _sine_poses(t, 1.0), np.ones(300, bool), slice(30, -30)
    known = _lag_frames(P[mid, 0, 3], _sine_poses(t, 1.0, delay=3 / 30.0)[mid, 0, 3])
    assert abs(known - 3.0) < 0.1  # the lag measure reads a known delay
    S = smooth_poses(P, valid, t, PoseFilter())
    angle = lambda Q: Rotation.from_matrix(Q[:, :3, :3]).as_rotvec()[:, 1]  # noqa: E731
    assert abs(_lag_frames(P[mid, 0, 3], S[mid, 0, 3])) < 0.02
    assert abs(_lag_frames(angle(P)[mid], angle(S)[mid])) < 0.02
    assert 0.98 < np.ptp(S[mid, 0, 3]) / np.ptp(P[mid, 0, 3]) <= 1.0  # 1 Hz passes (gain 0.989)
    w = PoseFilter().frames(t)
    causal = np.convolve(P[:, 0, 3], np.ones(w) / w)[: len(t)]
    assert abs(_lag_frames(P[mid, 0, 3], causal[mid]) - (w - 1) / 2) < 0.1  # 6 frames = 200 ms


def test_filter_keeps_gaps_and_constant_twists() -> None:
    t = np.arange(40) / 30.0
    twist = make_pose(Rotation.from_rotvec(np.outer(1.5 * t, [0.0, 0.0, 1.0])).as_matrix(), np.outer(t, [0.3, 0.0, 0.1]))
    valid = np.ones(40, bool)
    valid[18:21] = False
    P = np.where(valid[:, None, None], twist, np.nan)
    S = smooth_poses(P, valid, t, PoseFilter())
    assert np.isnan(S[~valid]).all()
    np.testing.assert_allclose(S[valid], twist[valid], atol=1e-12)  # linear motion and a constant twist pass exactly


def test_benchmark_script_prints_the_table_and_says_whether_the_target_is_met(tmp_path, capsys) -> None:
    import importlib.util

    spec = importlib.util.spec_from_file_location("arm_real_takes", REPO / "benchmarks" / "arm_real_takes.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    out = tmp_path / "rows.json"
    assert bench.main(["--arms", "sawyer", "so100", "--takes", "hot3d", "--json-out", str(out)]) == 0  # so100: not held
    rows = {r["arm"]: r for r in json.loads(out.read_text())}
    assert rows["sawyer"]["meets_target"] and rows["sawyer"]["within_2mm_20mrad"] == 1.0
    assert not rows["so100"]["meets_target"] and "hot3d  so100" in capsys.readouterr().out
