"""The augmenters on the bundled real takes: TACO (one right hand picks up a roller) and HOT3D (two hands, six
objects, nothing lifted). The holds come from the grasp estimator through the canonical actions; a take without a
hold of an object is refused with a reason; the mirror swaps a real two-hand capture.

The kept rates (every output replayed in MuJoCo) are measured by ``benchmarks/augment_real.py`` (docs/data_engine.md);
here one mirrored HOT3D replay keeps the time down.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh
from rwsdk_augment import AugmentationRejected, find_holds, replay_outcomes
from rwsdk_augment.geometry import S
from rwsdk_augment.mesh_library import load_library
from rwsdk_augment.mirror import HandMirror
from rwsdk_augment.object_swap import ObjectSwap
from rwsdk_augment.trajectory import TrajectoryAugmenter

import rwsdk
from rwsdk.errors import ValidationError

ROOT = Path(__file__).resolve().parents[3]
TACO = ROOT / "plugins" / "rwsdk-readers" / "tests" / "data" / "hoi_taco" / "taco_20231104_010.npz"
HOT3D = ROOT / "tests" / "data" / "hot3d" / "P0003_c701bd11"
TRUTH = (23, 117)  # the roller moves with the hand (hoi_taco/grasp_truth.json "grasp")


def _canonical(path: Path) -> rwsdk.HOIDemo:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # TACO's MANO hand notes
        return rwsdk.canonicalize(rwsdk.load_demo(path))[0]


@pytest.fixture(scope="module")
def taco():
    if not TACO.exists():
        pytest.skip("the bundled TACO take (rwsdk-readers test data) is not in this checkout")
    return _canonical(TACO)


@pytest.fixture(scope="module")
def taco_actions(taco):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return rwsdk.canonical_actions(taco, hands=("right",))


@pytest.fixture(scope="module")
def hot3d():
    return _canonical(HOT3D)


def test_taco_holds_are_the_grasp_estimators(taco, taco_actions):
    assert taco.segments == ()  # a recording: nothing labelled
    holds = find_holds(taco, "test")
    grasp = taco_actions.grasps["right"]
    assert holds.source == "grasp estimator robowheel_grasp" and holds.side == "right" and holds.object == "roller"
    assert holds.segments == grasp.segments
    (hold,) = holds.holds
    assert hold.start <= TRUTH[0] + 3 and hold.end >= TRUTH[1] - 3  # covers the real grasp
    from_actions = find_holds(taco_actions, "test")
    assert from_actions.source == "canonical actions" and from_actions.holds == holds.holds


def test_taco_trajectory_remaps_pre_grasp_hold_and_post_release(taco, taco_actions):
    aug = TrajectoryAugmenter().augment(taco_actions, count=2, seed=1, xy_range=0.05, yaw_range=0.3)
    (hold,) = [s for s in taco_actions.grasps["right"].segments if s.label == "hold"]
    f, e, n = hold.start, hold.end, taco.num_frames
    assert e < n - 1  # the take has a post-release part
    src_w, src_o = taco.hands[0].wrist_pose, taco.object("roller").poses
    for d in aug:
        rec = d.provenance["augmentation"][-1]
        T = np.array(rec["T_o"])
        assert rec["holds"] == [[f, e]] and rec["held_object"] == "roller" and not np.allclose(T, np.eye(4))
        assert d.segments == taco_actions.grasps["right"].segments  # carried for the replay and the next stages
        w, o = d.hands[0].wrist_pose, d.object("roller").poses
        np.testing.assert_allclose(o, T @ src_o, atol=1e-12)  # after release it stays where it was put, moved by T_o
        np.testing.assert_allclose(w[0], src_w[0], atol=1e-12)  # start kept (position and orientation)
        np.testing.assert_allclose(w[-1], src_w[-1], atol=1e-12)  # the hand ends where the human's did
        rel0 = np.linalg.inv(src_o[f:e]) @ src_w[f:e]
        np.testing.assert_allclose(np.linalg.inv(o[f:e]) @ w[f:e], rel0, atol=1e-9)  # grasp unchanged on the object
        d_l = T[:3, :3] @ src_w[e - 1, :3, 3] + T[:3, 3] - src_w[e - 1, :3, 3]  # displacement where it let go
        np.testing.assert_allclose(w[e, :3, 3], src_w[e, :3, 3] + d_l, atol=1e-12)  # leaves from there
        np.testing.assert_allclose(w[e, :3, :3], T[:3, :3] @ src_w[e, :3, :3], atol=1e-12)
        j = e + (n - 1 - e) // 2
        np.testing.assert_allclose(w[j, :3, 3], src_w[j, :3, 3] + (1 - (j - e) / (n - 1 - e)) * d_l, atol=1e-12)
        d_f = T[:3, :3] @ src_w[f, :3, 3] + T[:3, 3] - src_w[f, :3, 3]
        k = f // 2
        np.testing.assert_allclose(w[k, :3, 3], src_w[k, :3, 3] + (k / f) * d_f, atol=1e-12)  # linear anchor offset
        kp = d.hands[0].keypoints  # keypoints ride with the wrist
        rel_kp = np.einsum("tji,tkj->tki", src_w[:, :3, :3], taco.hands[0].keypoints - src_w[:, None, :3, 3])
        np.testing.assert_allclose(np.einsum("tji,tkj->tki", w[:, :3, :3], kp - w[:, None, :3, 3]), rel_kp, atol=1e-9)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        again = rwsdk.canonical_actions(aug[0].replace(segments=()), hands=("right",)).grasps["right"]
    assert again.segments == taco_actions.grasps["right"].segments  # the estimator finds the same hold on the output
    rigid = TrajectoryAugmenter().augment(taco_actions, count=1, seed=1, post_release="rigid")[0]
    T = np.array(rigid.provenance["augmentation"][-1]["T_o"])
    np.testing.assert_allclose(rigid.hands[0].wrist_pose[-1], T @ src_w[-1], atol=1e-9)  # the old behaviour


def test_hot3d_has_no_hold_so_hold_augmenters_refuse_with_the_reason(hot3d):
    for aug in (TrajectoryAugmenter(), ObjectSwap()):
        with pytest.raises(AugmentationRejected, match="no hold of an object") as exc:
            aug.augment(hot3d, replay_check=False) if isinstance(aug, ObjectSwap) else aug.augment(hot3d)
        assert "right: hold [0, 34) on no object (pinch)" in exc.value.reason  # what the estimator found
    names = {o.name: o.mesh is not None for o in hot3d.objects}
    assert names["mug_white"] is False and names["keyboard"] is True
    with pytest.raises(AugmentationRejected, match=r"objects\[mug_white\]\.mesh is None"):
        ObjectSwap().augment(hot3d, object="mug_white", replay_check=False)
    with pytest.raises(ValidationError, match=r"object_swap\.object"):
        ObjectSwap().augment(hot3d, object="teapot", replay_check=False)
    out = ObjectSwap().augment(hot3d, object="keyboard", k=1, replay_check=False)  # named and meshed: swapped
    assert out[0].provenance["augmentation"][-1]["object"] == "keyboard"


def test_taco_object_swap_swaps_the_held_roller(taco):
    lib = [e for e in load_library() if e.name.startswith("primitive_")]
    out = ObjectSwap().augment(taco, k=2, library=lib, replay_check=False)
    src = taco.object("roller").load_mesh()
    for d in out:
        rec = d.provenance["augmentation"][-1]
        assert rec["object"] == "roller" and rec["held_object"] == "roller" and rec["holds_source"].startswith("grasp")
        roller = d.object("roller")
        assert isinstance(roller.mesh, trimesh.Trimesh) and roller.uid == rec["substitute"]
        assert np.abs(roller.mesh.bounds - src.bounds).max() < 1e-3  # bound to the roller's box
        assert [s.label for s in d.segments] == ["open", "hold", "open"]


def test_hand_mirror_swaps_a_real_two_hand_capture(hot3d):
    (m,) = HandMirror().augment(hot3d)
    assert sorted(h.side for h in hot3d.hands) == sorted(h.side for h in m.hands) == ["left", "right"]
    for side, other in (("left", "right"), ("right", "left")):
        np.testing.assert_allclose(m.hand(other).keypoints, hot3d.hand(side).keypoints @ S.T, atol=1e-12)
        R = hot3d.hand(side).wrist_pose[:, :3, :3]
        np.testing.assert_allclose(m.hand(other).wrist_pose[:, :3, :3], S @ R @ S @ np.diag([-1.0, 1, -1]), atol=1e-12)
    for o, om in zip(hot3d.objects, m.objects):
        np.testing.assert_allclose(om.poses[:, :3, 3], o.poses[:, :3, 3] * [-1, 1, 1])
    # the mirrored capture replays on an arm (nothing is lifted in the excerpt: the objects must stay put)
    (out,) = replay_outcomes([m], "panda", mode="physics", retarget_options={"retime": True})
    assert out.kept, out.reason
    assert out.report.mode == "physics" and out.report.object_pos_error < 0.03


def test_augmented_taco_demo_is_carried_in_physics(taco):
    """The real grasp moved by T_o and replayed: iiwa7 with the mesh grasp site (robowheel_grasp grasp_site=True)
    carries the roller of the first of two draws (measured 2026-12-24: draw 0 kept, draw 1 dropped in the jaws;
    benchmarks/augment_real.py has all seven arms)."""
    aug = TrajectoryAugmenter().augment(taco, count=2, seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        outs = replay_outcomes(
            aug, "iiwa7", mode="physics", retarget_options={"retime": True, "estimator_options": {"grasp_site": True}},
            replay_options={"hold_rot_tol": 0.3},
        )  # fmt: skip
    kept = [o for o in outs if o.kept]
    assert kept, [o.reason for o in outs]
    for o in kept:
        assert o.report.mode == "physics" and o.report.object == "roller"
        (hold,) = o.report.holds
        assert hold["sim_lift"] > 0.5 * hold["human_lift"] > 0.05  # lifted as the human did, at the moved place
        goal = o.demo.object("roller").poses[-1, :3, 3]
        assert np.linalg.norm(goal - taco.object("roller").poses[-1, :3, 3]) > 0.01  # the goal really moved
    assert all(o.reason for o in outs if not o.kept)  # a dropped one says why
