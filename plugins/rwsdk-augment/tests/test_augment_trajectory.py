"""trajectory augmenter: the anchor-remap formula, the object transform, and replay of the outputs."""

from __future__ import annotations

import numpy as np
import pytest
from rwsdk_augment import AugmentationRejected, keep_replayable
from rwsdk_augment.trajectory import TrajectoryAugmenter, object_transform, remap

import rwsdk
from rwsdk.errors import ValidationError


@pytest.fixture(scope="module")
def demo():
    return rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=1))[0]


def test_remap_formula():
    rng = np.random.default_rng(3)
    p = rng.normal(size=(20, 3))
    T = object_transform(np.array([0.1, 0.0, 0.0]), np.array([0.03, -0.02]), 0.2)
    out = remap(p, T, 10)
    np.testing.assert_allclose(out[0], p[0])  # start anchor kept
    np.testing.assert_allclose(out[10:], p[10:] @ T[:3, :3].T + T[:3, 3])  # hold on: rigid T_o
    a = 5 / 10
    hat_e = T[:3, :3] @ p[10] + T[:3, 3]
    np.testing.assert_allclose(out[5], p[0] + a * (hat_e - p[0]) + p[5] - (p[0] + a * (p[10] - p[0])))
    # with a release at 15: rigid on [10, 15), then from T_o p_15 back to the kept end p_19
    out = remap(p, T, 10, 15)
    np.testing.assert_allclose(out[10:15], p[10:15] @ T[:3, :3].T + T[:3, 3])
    np.testing.assert_allclose(out[19], p[19])
    d_l = T[:3, :3] @ p[14] + T[:3, 3] - p[14]  # the displacement where the hand lets go
    np.testing.assert_allclose(out[15], p[15] + d_l)
    np.testing.assert_allclose(out[17], p[17] + (1 - 2 / 4) * d_l)
    np.testing.assert_allclose(out[:10], remap(p, T, 10)[:10])  # the release does not change the approach


def test_hold_gets_object_transform(demo):
    aug = rwsdk.get_plugin("augmenter", "trajectory").augment(demo, count=2, seed=4)
    assert len(aug) == 2
    hold = next(s for s in demo.segments if s.label == "hold")
    for d in aug:
        T = np.array(d.provenance["augmentation"][-1]["T_o"])
        np.testing.assert_allclose(d.objects[0].poses, T @ demo.objects[0].poses, atol=1e-12)
        rel0 = np.linalg.inv(demo.objects[0].poses[hold.start : hold.end]) @ demo.hands[0].wrist_pose[hold.start : hold.end]
        rel1 = np.linalg.inv(d.objects[0].poses[hold.start : hold.end]) @ d.hands[0].wrist_pose[hold.start : hold.end]
        np.testing.assert_allclose(rel1, rel0, atol=1e-9)  # the grasp is unchanged in the object frame
        np.testing.assert_allclose(d.hands[0].wrist_pose[0, :3, 3], demo.hands[0].wrist_pose[0, :3, 3])
        assert not np.allclose(T, np.eye(4))


def test_bad_options(demo):
    aug = TrajectoryAugmenter()
    with pytest.raises(ValidationError):
        aug.augment(demo, count=0)
    with pytest.raises(ValidationError, match="options"):
        aug.augment(demo, colour="red")
    with pytest.raises(ValidationError, match="post_release"):
        aug.augment(demo, post_release="keep")
    with pytest.raises(AugmentationRejected, match="no hold of an object"):  # no object: the estimator finds a pinch
        aug.augment(demo.replace(objects=(), segments=()))


def test_unlabelled_demo_takes_the_grasp_estimators_holds(demo):
    """Without labelled segments the holds come from the canonical actions (the grasp estimator), not from a guess."""
    bare = demo.replace(segments=())
    grasp = rwsdk.canonical_actions(bare, hands=("right",)).grasps["right"]
    hold = next(s for s in grasp.segments if s.label == "hold")
    labelled = next(s for s in demo.segments if s.label == "hold")
    assert abs(hold.start - labelled.start) <= 3 and abs(hold.end - labelled.end) <= 3  # the estimator finds the hold
    out = TrajectoryAugmenter().augment(bare, count=1, seed=2)[0]
    assert out.segments == grasp.segments
    rec = out.provenance["augmentation"][-1]
    assert rec["holds_source"] == "grasp estimator robowheel_grasp" and rec["holds"] == [[hold.start, hold.end]]
    assert TrajectoryAugmenter().augment(demo, count=1, seed=2)[0].provenance["augmentation"][-1]["holds_source"] == (
        "demo segments"
    )


def test_augmented_demos_replay(demo):
    aug = TrajectoryAugmenter().augment(demo, count=3, seed=0, xy_range=0.04, yaw_range=0.25)
    kept = keep_replayable(aug, "panda")
    assert len(kept) >= 2, f"{len(kept)} of 3 augmented demos replayed"
    for _, _, rep in kept:
        assert rep.success and rep.object_pos_error < 0.05
