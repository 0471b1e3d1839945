"""kNN gesture classifier: shipped prototypes, held-out accuracy, refit / save / load, bad files."""

from __future__ import annotations

import numpy as np
import pytest
from grasp_testlib import phase_truth
from rwsdk_grasp import GestureClassifier, GripperPoseEstimator, hand_features
from rwsdk_grasp.prototypes import build_prototypes, label_rule, main
from scipy.spatial.transform import Rotation

from rwsdk import errors
from rwsdk.synthetic import generate_pick_and_place, real_hand_shapes


@pytest.fixture(scope="module")
def real():
    kp = real_hand_shapes()
    feats = hand_features(kp)
    return kp, feats, label_rule(feats)


def test_shipped_prototypes_rebuild_from_the_real_data(real, tmp_path):
    kp, _, _ = real
    shipped = GestureClassifier.from_prototypes()
    rebuilt = build_prototypes(kp)
    np.testing.assert_allclose(shipped.features, rebuilt.features, atol=1e-12)
    np.testing.assert_array_equal(shipped.labels, rebuilt.labels)
    assert shipped.k == 5 and len(shipped.labels) == 311 and shipped.labels.sum() == 14
    assert "finger_only iff" in str(shipped.meta["rule"])
    np.testing.assert_array_equal(shipped.meta["frames"], np.arange(0, 621, 2))
    assert main([str(tmp_path / "p.npz")]) == 0
    np.testing.assert_array_equal(GestureClassifier.from_prototypes(tmp_path / "p.npz").labels, shipped.labels)


def test_held_out_real_frames(real):
    _, feats, labels = real
    odd = np.arange(1, 621, 2)
    pred = GestureClassifier.from_prototypes().predict(feats[odd])
    acc = (pred == labels[odd]).mean()
    recall = (pred[labels[odd] == 1] == 1).mean()
    assert (labels[odd] == 1).sum() == 13
    assert acc >= 0.98 and recall >= 0.9, (acc, recall)


def test_features_invariant_to_scale_rigid_motion_and_mirror(real):
    kp, feats, _ = real
    R = Rotation.random(random_state=11).as_matrix()
    moved = 1.3 * kp @ R.T + np.array([0.2, -0.1, 0.5])
    np.testing.assert_allclose(hand_features(moved), feats, atol=1e-9)
    np.testing.assert_allclose(hand_features(kp * [1, -1, 1]), feats, atol=1e-12)


@pytest.mark.parametrize("grasp", ["whole_hand", "finger_only"])
@pytest.mark.parametrize("side", ["right", "left"])
def test_accuracy_on_synthetic_demos(grasp, side):
    accs = []
    for seed in range(3):
        demo = generate_pick_and_place(seed, side=side, grasp=grasp, keypoint_noise=0.002)
        out = GripperPoseEstimator().estimate(demo, side=side)
        truth = phase_truth(demo)
        m = truth >= 0
        accs.append((out.raw_gesture[m] == truth[m]).mean())
        assert (out.gesture[m] == truth[m]).mean() == 1.0
    assert min(accs) >= 0.97, accs


def test_refit_save_load_roundtrip(tmp_path):
    rng = np.random.default_rng(0)
    X = np.concatenate([rng.normal(0, 1, (20, 11)), rng.normal(4, 1, (20, 11))])
    y = np.array(["whole_hand"] * 20 + ["finger_only"] * 20)
    clf = GestureClassifier.fit(X, y, k=3, meta={"note": np.array("test")})
    Q = rng.normal(2, 2, (50, 11))
    path = clf.save(tmp_path / "protos.npz")
    back = GestureClassifier.from_prototypes(path)
    np.testing.assert_array_equal(back.predict(Q), clf.predict(Q))
    assert back.k == 3 and str(back.meta["note"]) == "test"
    assert clf.predict(np.full(11, 4.0)) == 1 and clf.predict(np.zeros(11)) == 0
    assert clf.predict(np.full(11, np.nan)) == -1
    np.testing.assert_array_equal(clf.predict(Q.reshape(5, 10, 11)), clf.predict(Q).reshape(5, 10))  # batch = flat


def test_bad_prototypes_are_typed_errors(tmp_path):
    with pytest.raises(errors.ValidationError, match="labels"):
        GestureClassifier.fit(np.zeros((3, 11)), [0, 1, 2])
    with pytest.raises(errors.ShapeError):
        GestureClassifier.fit(np.zeros((3, 4)), [0, 1, 0])
    with pytest.raises(errors.ValidationError, match="k"):
        GestureClassifier.fit(np.zeros((3, 11)), [0, 1, 0], k=5)
    with pytest.raises(errors.ValidationError, match="names"):
        GestureClassifier.fit(np.zeros((2, 11)), ["fist", "whole_hand"])
    bad = tmp_path / "bad.npz"
    np.savez(bad, features=np.zeros((2, 11)))
    with pytest.raises(errors.FileFormatError, match="labels"):
        GestureClassifier.from_prototypes(bad)
    (tmp_path / "junk.npz").write_text("not a zip")
    with pytest.raises(errors.FileFormatError, match="junk"):
        GestureClassifier.from_prototypes(tmp_path / "junk.npz")
    with pytest.raises(errors.FileFormatError):
        GestureClassifier.from_prototypes(tmp_path / "missing.npz")
