"""`rwsdk retarget` and `rwsdk demo` end to end: files written, reports truthful, errors contained."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from test_cli import assert_one_line_error, run

import rwsdk
from rwsdk.conventions import pose_errors

pytest.importorskip("rwsdk_arms", reason="the first-party arms distribution is not installed")
ROOT = Path(__file__).resolve().parents[1]
REPORT_KEYS = {
    "embodiment",
    "frames",
    "converged_frames",
    "max_pos_err_m",
    "max_rot_err_rad",
    "limit_violations",
    "self_collisions",
    "gripper_switches",
    "ms_per_frame",
}


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    return rwsdk.save(rwsdk.load_sample("pick_and_place"), tmp_path_factory.mktemp("s") / "pick.npz")


def test_retarget_two_arms_writes_truthful_reports(sample, tmp_path):
    out = tmp_path / "out"
    doc = json.loads(
        run("retarget", str(sample), "--embodiment", "panda", "ur5e", "--out", str(out), "--json", check=True).stdout
    )
    assert [r["embodiment"] for r in doc["reports"]] == ["panda", "ur5e"]
    assert json.loads((out / "report.json").read_text()) == doc
    for report in doc["reports"]:
        assert REPORT_KEYS <= set(report)
        name = report["embodiment"]
        assert json.loads((out / name / "report.json").read_text())["frames"] == report["frames"]
        traj = rwsdk.load_trajectory(out / name / "trajectory.npz")
        emb = rwsdk.get_embodiment(name)
        # independent re-check: Pinocchio FK of the saved joints against the saved targets
        reached = emb.model.fk_batch(traj.q[:, : emb.model.nq])
        pos, rot = pose_errors(reached, traj.targets)
        assert report["max_pos_err_m"] == pytest.approx(np.nanmax(pos), rel=1e-6, abs=1e-12)
        assert report["max_rot_err_rad"] == pytest.approx(np.nanmax(rot), rel=1e-6, abs=1e-9)
        assert report["converged_frames"] == int(((pos < 1e-4) & (rot < 1e-3)).sum())
        lo, hi = emb.joint_limits()
        arm_q = traj.q[:, : len(lo)]
        assert report["limit_violations"] == int(((arm_q < lo - 1e-9) | (arm_q > hi + 1e-9)).any(axis=1).sum()) == 0
        assert report["frames"] == 120 and report["converged_frames"] == 120
        assert report["gripper_switches"] == 2  # one grasp, one release


def test_repeated_embodiment_flags_add_up(sample, tmp_path):
    """``-e panda -e ur5e`` retargets both, as ``-e panda ur5e`` does (a repeated flag kept only the last)."""
    doc = json.loads(run("retarget", str(sample), "-e", "panda", "-e", "ur5e", "--json", check=True).stdout)
    assert [r["embodiment"] for r in doc["reports"]] == ["panda", "ur5e"]


def test_single_embodiment_report_is_flat(sample, tmp_path):
    doc = json.loads(run("retarget", str(sample), "-e", "xarm7", "--out", str(tmp_path), "--json", check=True).stdout)
    assert doc["embodiment"] == "xarm7" and REPORT_KEYS <= set(doc)


def test_a_failing_embodiment_does_not_lose_the_others(sample, tmp_path):
    proc = run("retarget", str(sample), "-e", "panda", "no-such-arm", "--out", str(tmp_path))
    assert proc.returncode == 1
    assert_one_line_error(proc, "no-such-arm", "no embodiment plugin named 'no-such-arm'")
    assert rwsdk.load_trajectory(tmp_path / "panda" / "trajectory.npz").num_frames == 120
    assert "error" in json.loads((tmp_path / "no-such-arm" / "report.json").read_text())


def test_unknown_backend_is_a_one_line_error(sample, tmp_path):
    proc = run("retarget", str(sample), "-e", "panda", "--ik-backend", "nope", "--out", str(tmp_path))
    assert_one_line_error(proc, "nope")


def test_all_arms_alias_covers_the_seven_arms():
    from rwsdk.retargeting import expand_embodiments

    assert set(expand_embodiments(["all-arms"])) == {"ur5e", "panda", "iiwa7", "kinova_gen3", "sawyer", "xarm7", "so100"}


def test_json_stdout_stays_one_document_when_native_libraries_print(tmp_path):
    pytest.importorskip("rwsdk_hands", reason="the first-party hands distribution is not installed")
    keypoints = rwsdk.__file__.replace("__init__.py", "samples/mediapipe_right_hand/right_hand_keypoints.npy")
    # the Inspire MJCF makes Pinocchio's parser print warnings on file descriptor 1
    proc = run("retarget", keypoints, "-e", "inspire-right", "--out", str(tmp_path), "--json", check=True)
    doc = json.loads(proc.stdout)
    assert doc["embodiment"] == "inspire-right" and doc["hand_metrics"]["valid_frames"] == 621


def test_retime_reaches_the_real_grasp_for_arms_and_leaves_hands_alone(tmp_path):
    """``--retime`` on the real TACO take: the arm is slowed down where it lags (more frames, mapped back to the
    demo's clock) and reaches more frames; the hand takes no such option and is retargeted as before."""
    taco = ROOT / "plugins" / "rwsdk-readers" / "tests" / "data" / "hoi_taco" / "taco_20231104_010.npz"
    plain = json.loads(run("retarget", str(taco), "-e", "iiwa7", "allegro-right", "--json", check=True).stdout)
    out = tmp_path / "out"
    timed = json.loads(
        run("retarget", str(taco), "-e", "iiwa7", "allegro-right", "--retime", "--out", str(out), "--json", check=True).stdout
    )
    (arm0, hand0), (arm1, hand1) = plain["reports"], timed["reports"]
    assert arm0["frames"] == 135 and arm1["frames"] > 135
    assert arm1["frames_within_2mm_20mrad"] / arm1["frames"] > arm0["frames_within_2mm_20mrad"] / arm0["frames"]
    assert rwsdk.load_trajectory(out / "iiwa7" / "trajectory.npz").metadata["retime"]["retimed"]
    assert hand1["frames"] == hand0["frames"] == 135
