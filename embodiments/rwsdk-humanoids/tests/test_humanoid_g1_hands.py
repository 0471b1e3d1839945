"""G1 with Dex3-1 hands: the body as g1, the finger columns from the dex3 hand retargeting (HOT3D) or at posture (CMU)."""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import numpy as np
import pytest

import rwsdk
from rwsdk.embodiments.humanoid import HumanoidEmbodiment
from rwsdk.embodiments.humanoid.model import configurations, frame_positions
from rwsdk.embodiments.spec import load_spec
from rwsdk.errors import FileFormatError
from rwsdk_humanoids import robots_dir

from humanoid_helpers import REPO, cmu_demo, edited_robot_dir, embodiment

HOT3D = REPO / "tests" / "data" / "hot3d" / "P0003_c701bd11"
HAND_JOINTS = ("index_0", "index_1", "middle_0", "middle_1", "thumb_0", "thumb_1", "thumb_2")


@functools.cache
def _hot3d() -> rwsdk.HOIDemo:
    if not HOT3D.is_dir():
        pytest.skip(f"the HOT3D sample is missing: {HOT3D}")
    return rwsdk.canonicalize(rwsdk.load_demo(HOT3D))[0]


@functools.cache
def _hot3d_trajectory() -> rwsdk.RobotTrajectory:
    return embodiment("g1_hands").retarget(_hot3d(), floor_z=-0.9)


def _hand_columns(emb, side: str) -> list[int]:
    return [emb.joint_names.index(f"{side}_hand_{j}_joint") for j in HAND_JOINTS]


def test_spec_is_g1_on_the_with_hand_model() -> None:
    g1, gh = load_spec(robots_dir() / "g1"), load_spec(robots_dir() / "g1_hands")
    assert gh.dof == 43 and gh.model.path.endswith("g1_29dof_with_hand_rev_1_0.urdf")
    assert gh.hands == {"left": "rwsdk_hands:dex3", "right": "rwsdk_hands:dex3"}
    assert gh.home == g1.home and g1.hands == {}
    # g1's weights; more iterations: the finger joints move in the solve on contact frames
    assert {**gh.retarget, "max_iters": g1.retarget["max_iters"]} == g1.retarget and gh.retarget["max_iters"] == 10
    assert [(p.human, p.link, p.parent, p.weight, tuple(p.offset)) for p in gh.body_map] == [
        (p.human, p.link, p.parent, p.weight, tuple(p.offset)) for p in g1.body_map
    ]
    assert all(np.array_equal(a.corners, b.corners) and a.frame == b.frame for a, b in zip(gh.feet, g1.feet, strict=True))
    emb = embodiment("g1_hands")
    assert emb.info()["hands"] == {"left": "dex3-left", "right": "dex3-right"}
    for side in ("left", "right"):
        hc = emb.hands[side]
        assert hc.embodiment.name == f"dex3-{side}" and [emb.joint_names[c] for c in hc.columns] == list(hc.joint_names)
        lo, hi = emb.joint_limits()
        np.testing.assert_array_equal(hc.embodiment.joint_limits()[0], lo[hc.columns])
        np.testing.assert_array_equal(hc.embodiment.joint_limits()[1], hi[hc.columns])


def test_cmu_walk_body_as_g1_fingers_at_posture() -> None:
    emb = embodiment("g1_hands")
    traj = emb.retarget(cmu_demo())
    assert traj.q.shape == (994, 43 + 7) and traj.joint_names == emb.joint_names
    lo, hi = emb.joint_limits()
    assert (traj.q[:, :43] >= lo - 1e-9).all() and (traj.q[:, :43] <= hi + 1e-9).all() and not traj.limit_violation.any()
    home = emb.model.q_home[7:]
    for side in ("left", "right"):
        cols = _hand_columns(emb, side)
        assert (traj.q[:, cols] == home[cols]).all()  # no hand track: exactly the standing posture
        assert traj.metadata["hands"][side]["source"] == "standing_posture"
    # the g1 bounds of test_humanoid_cmu.py (sliding, penetration, keypoint error)
    m = traj.metadata["humanoid_metrics"]
    assert m["foot_sliding_max_m"] < 0.005 and m["max_ground_penetration_m"] < 0.006
    # regression pins (measured 2026-12-24: 17.9 mm mean, 227 mm max; 10 % slack, see test_humanoid_cmu.py)
    assert m["keypoint_error_mean_m"] < 0.03
    assert m["keypoint_error_mean_m"] <= 1.10 * 0.01789 and m["keypoint_error_max_m"] <= 1.10 * 0.2272, m
    # re-counted on the final joints (measured 54 of 994 frames: the open Dex3 hands near the hips)
    assert m["self_collision_frames"] == int(traj.self_collision.sum()) < 80
    assert traj.self_collision.tolist() == emb._self_collisions(configurations(emb.model, traj.q)).tolist()


def test_hot3d_fingers_from_the_hand_retargeting(tmp_path: Path) -> None:
    import pinocchio as pin

    from rwsdk.io.native import load_trajectory, save_trajectory

    emb, demo, traj = embodiment("g1_hands"), _hot3d(), _hot3d_trajectory()
    hm = emb.model
    assert traj.metadata["mode"] == "upper_body" and traj.q.shape == (demo.num_frames, 50)
    lo, hi = emb.joint_limits()
    assert (traj.q[:, :43] >= lo - 1e-12).all() and (traj.q[:, :43] <= hi + 1e-12).all()
    qs = configurations(hm, traj.q)
    moved = 0.0
    for side in ("left", "right"):
        hc, meta = emb.hands[side], traj.metadata["hands"][side]
        assert meta["source"] == "hand_retarget" and meta["embodiment"] == f"dex3-{side}"
        assert meta["columns"] == [emb.joint_names[c] for c in hc.columns]
        moved = max(moved, float(np.ptp(traj.q[:, hc.columns], axis=0).max()))
        # the hand retargeting's own output, on its own
        ref = hc.embodiment.retarget(demo, hand=side, wrist="fixed")
        np.testing.assert_array_equal(traj.q[:, hc.columns], hc.embodiment.kinematics.full(ref.q))
        ok = np.isfinite(ref.pos_residual)
        assert np.allclose(np.array(meta["fingertip_residual_m"], dtype=float)[ok], ref.pos_residual[ok], atol=1e-12)
        assert meta["hand_metrics"] == ref.metadata["hand_metrics"] and meta["hand_metrics"]["limit_violations"] == 0
        # fingertips by the humanoid's FK, in its palm frame, = the hand embodiment's points of its own solution
        sd = hc.embodiment.side_spec
        palm, fids = hm.model.getFrameId(sd.palm_frame), [hm.model.getFrameId(p.frame) for p in sd.points]
        got = np.empty((len(qs), len(sd.points), 3))
        for t, q in enumerate(qs):
            pin.framesForwardKinematics(hm.model, hm.data, q)
            inv = hm.data.oMf[palm].inverse()
            got[t] = [inv.act(hm.data.oMf[f].act(p.xyz)) for f, p in zip(fids, sd.points, strict=True)]
        assert np.abs(got - hc.embodiment.points(ref.q)).max() < 1e-9
    assert moved > 0.2  # the fingers follow the real hands (measured 0.27 rad on the left index)
    back = load_trajectory(save_trajectory(traj, tmp_path / "g1_hands.rwsdk"))
    np.testing.assert_array_equal(back.q, traj.q)
    assert back.metadata["hands"]["left"]["columns"] == traj.metadata["hands"]["left"]["columns"]
    # the wrists still come from the body solve (the g1 bound of test_humanoid_upper_body.py)
    names = [p.human for p in emb.spec.body_map]
    for h in demo.hands:
        k = names.index(f"{h.side}_wrist")
        reached = np.stack([frame_positions(hm, q, [hm.point_ids[k]])[0] for q in qs])
        assert np.median(np.linalg.norm(reached[h.valid] - h.wrist_pose[h.valid, :3, 3], axis=1)) < 0.01


def test_side_without_a_hand_track_stays_at_posture() -> None:
    emb, demo = embodiment("g1_hands"), _hot3d()
    right = next(h for h in demo.hands if h.side == "right")
    traj = emb.retarget(dataclasses.replace(demo, hands=(right,)), floor_z=-0.9, hand_objective="dexpilot")
    cols = _hand_columns(emb, "left")
    assert (traj.q[:, cols] == emb.model.q_home[7:][cols]).all()
    assert traj.metadata["hands"]["left"]["source"] == "standing_posture"
    assert traj.metadata["hands"]["right"]["objective"] == "dexpilot"
    np.testing.assert_array_equal(traj.q[:, _hand_columns(emb, "right")],
                                  emb.hands["right"].embodiment.retarget(demo, objective="dexpilot").q)  # fmt: skip


def test_unknown_hand_objective_is_a_typed_error() -> None:
    from rwsdk.errors import ValidationError

    with pytest.raises(ValidationError, match="hand_objective"):
        embodiment("g1_hands").retarget(_hot3d(), floor_z=-0.9, hand_objective="magic")


def test_unknown_hand_id_is_a_typed_error(tmp_path: Path) -> None:
    d = edited_robot_dir(tmp_path, "g1_hands", 'left = "rwsdk_hands:dex3"', 'left = "rwsdk_hands:dex9"')
    emb = HumanoidEmbodiment.from_directory(d)
    with pytest.raises(FileFormatError, match=r"\[hands\]\.left = 'rwsdk_hands:dex9'.*no robot directory 'dex9'") as err:
        emb.retarget(_hot3d(), floor_z=-0.9)
    assert str(d / "spec.toml") in str(err.value)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [('left = "rwsdk_hands:dex3"', 'middle = "rwsdk_hands:dex3"', "[hands].middle: unknown side"),
     ('left = "rwsdk_hands:dex3"', 'left = "rwsdk_hands:dex3-left"', "[hands].left must be a hand robot reference"),
     ('left = "rwsdk_hands:dex3"', 'left = "dex3"', "[hands].left must be a hand robot reference"),
     ('left = "rwsdk_hands:dex3"', "left = 3", "[hands].left must be a hand robot reference"),
     ('left = "rwsdk_hands:dex3"\nright = "rwsdk_hands:dex3"', "", "[hands] must be a table of side -> hand robot reference")],
    ids=["side", "with-side", "no-package", "type", "empty"],
)  # fmt: skip
def test_broken_hands_table_names_the_key(tmp_path: Path, old: str, new: str, message: str) -> None:
    d = edited_robot_dir(tmp_path, "g1_hands", old, new)
    with pytest.raises(FileFormatError) as err:
        load_spec(d)
    assert message in str(err.value) and str(d / "spec.toml") in str(err.value)
