"""hand_mirror: the reflection formulas, side swap, screw exclusion, and replay of the mirrored demo."""

from __future__ import annotations

import numpy as np
import pytest
from rwsdk_augment import AugmentationRejected, keep_replayable
from rwsdk_augment.geometry import S
from rwsdk_augment.mirror import HandMirror, screw_about_z

import rwsdk
from rwsdk.conventions import rot_z
from rwsdk.errors import ValidationError


@pytest.fixture(scope="module")
def demo():
    return rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=0))[0]


def test_mirror_formulas(demo):
    m = rwsdk.get_plugin("augmenter", "hand_mirror").augment(demo)[0]
    h, hm = demo.hands[0], m.hands[0]
    assert (h.side, hm.side) == ("right", "left")
    assert all(s.hand == "left" for s in m.segments if s.hand)
    np.testing.assert_allclose(hm.keypoints[..., 0], -h.keypoints[..., 0])
    np.testing.assert_allclose(hm.keypoints[..., 1:], h.keypoints[..., 1:])
    Ry = np.diag([-1.0, 1.0, -1.0])
    k = 50
    np.testing.assert_allclose(hm.wrist_pose[k, :3, :3], S @ h.wrist_pose[k, :3, :3] @ S @ Ry, atol=1e-12)
    assert np.allclose(np.linalg.det(hm.wrist_pose[:, :3, :3]), 1.0)
    o, om = demo.objects[0], m.objects[0]
    np.testing.assert_allclose(om.poses[:, :3, 3], o.poses[:, :3, 3] * [-1, 1, 1])
    # same plane for hand and object: the mirrored wrist position seen from the mirrored object is the mirror image
    rel = np.linalg.inv(o.poses[k]) @ np.append(h.wrist_pose[k, :3, 3], 1.0)
    rel_m = np.linalg.inv(om.poses[k]) @ np.append(hm.wrist_pose[k, :3, 3], 1.0)
    np.testing.assert_allclose(rel_m[:3], S @ rel[:3], atol=1e-9)
    # mesh reflected in the object frame
    np.testing.assert_allclose(np.sort(om.mesh.vertices[:, 0]), np.sort(-o.mesh.vertices[:, 0]), atol=1e-12)
    assert om.mesh.is_winding_consistent and om.mesh.volume > 0


def test_mirror_twice_is_identity_on_keypoints(demo):
    mm = HandMirror().augment(HandMirror().augment(demo)[0])[0]
    np.testing.assert_allclose(mm.hands[0].keypoints, demo.hands[0].keypoints, atol=1e-12)
    np.testing.assert_allclose(mm.hands[0].wrist_pose, demo.hands[0].wrist_pose, atol=1e-12)
    assert mm.hands[0].side == "right"


def test_screw_motion_excluded(demo):
    h = demo.hands[0]
    angles = np.linspace(0.0, 1.2, demo.num_frames)  # a 1.2 rad turn about z, like opening a lid
    wrist = h.wrist_pose.copy()
    wrist[:, :3, :3] = np.stack([rot_z(a) for a in angles]) @ h.wrist_pose[0, :3, :3]
    screwing = demo.replace(hands=(h.__class__(**{**h.__dict__, "wrist_pose": wrist}),))
    assert screw_about_z(screwing) == pytest.approx(1.2, abs=0.2)
    with pytest.raises(AugmentationRejected, match="screw about z"):
        HandMirror().augment(screwing, screw_threshold=0.5)
    assert len(HandMirror().augment(screwing, screw_threshold=1.5)) == 1


def test_mirror_needs_canonical():
    with pytest.raises(ValidationError, match="canonical"):
        HandMirror().augment(rwsdk.generate_pick_and_place(seed=0))


def test_mirrored_demo_replays(demo):
    m = HandMirror().augment(demo)[0]
    kept = keep_replayable([m], "panda")
    assert len(kept) == 1
    _, traj, rep = kept[0]
    assert rep.success and traj.converged.mean() > 0.9
