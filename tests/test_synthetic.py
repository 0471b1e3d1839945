"""Synthetic pick-and-place demos: real hand shapes, rigid carry, known grasp frames, reachability."""

from __future__ import annotations

import numpy as np
import pytest

import rwsdk
from rwsdk import errors
from rwsdk.conventions import INDEX_MCP, MIDDLE_MCP, WRIST, invert_pose, transform_points
from rwsdk.synthetic import REAL_FRAMES, generate_pick_and_place, load_sample, minimum_jerk, real_hand_shapes

VARIANTS = [
    pytest.param({}, id="default"),
    pytest.param({"speed": 2.5}, id="fast"),
    pytest.param({"speed": 3.0, "side": "left"}, id="fast-left"),
    pytest.param({"grasp": "finger_only", "object_size": (0.03, 0.03, 0.05)}, id="pinch"),
]


def pairwise(kp: np.ndarray) -> np.ndarray:
    return np.linalg.norm(kp[:, None] - kp[None], axis=-1)


def test_real_wrist_frame_axes_are_as_documented():
    kp = real_hand_shapes()
    assert kp.shape == (621, 21, 3)
    np.testing.assert_allclose(kp[:, WRIST], 0.0, atol=1e-12)
    # +z: wrist -> middle MCP exactly
    np.testing.assert_allclose(kp[:, MIDDLE_MCP, :2], 0.0, atol=1e-9)
    assert (kp[:, MIDDLE_MCP, 2] > 0.07).all()
    # +y: thumb / index side; pinky on -y
    assert (kp[:, INDEX_MCP, 1] > 0.015).all() and (kp[:, 17, 1] < -0.02).all()
    # +x: palm normal on the palm side, within 30 deg of cross(index MCP, pinky MCP) in every frame (max 27)
    n = np.cross(kp[:, INDEX_MCP], kp[:, 17])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    assert (n[:, 0] > np.cos(np.deg2rad(30))).all()


def test_minimum_jerk_profile():
    t = np.linspace(0, 1, 2001)
    s = minimum_jerk(t)
    assert s[0] == 0.0 and s[-1] == 1.0 and np.all(np.diff(s) >= 0)
    v = np.gradient(s, t)
    assert abs(v[0]) < 1e-5 and abs(v[-1]) < 1e-5 and abs(v.max() - 1.875) < 1e-4
    assert minimum_jerk(np.array([-1.0, 2.0])).tolist() == [0.0, 1.0]


@pytest.mark.parametrize("kw", VARIANTS)
def test_rigid_hold_static_otherwise_and_segments(kw):
    demo = generate_pick_and_place(3, **kw)
    hand, box = demo.hands[0], demo.objects[0]
    g, r = demo.provenance["grasp_frame"], demo.provenance["release_frame"]
    assert [(s.label, s.start, s.end) for s in demo.segments] == [
        ("approach", 0, g),
        ("hold", g, r),
        ("open", r, demo.num_frames),
    ]
    rel = invert_pose(hand.wrist_pose[g:r]) @ box.poses[g:r]
    np.testing.assert_allclose(rel, np.broadcast_to(rel[0], rel.shape), atol=1e-12)
    np.testing.assert_allclose(box.poses[:g], np.broadcast_to(box.poses[0], (g, 4, 4)), atol=1e-15)
    assert np.linalg.norm(box.positions[g] - box.positions[0]) < 0.002  # the carry starts smoothly
    np.testing.assert_allclose(box.poses[r:], np.broadcast_to(box.poses[r], box.poses[r:].shape), atol=1e-15)
    # the place pose is where the carry ends: continuous at the release frame
    np.testing.assert_allclose(hand.wrist_pose[r] @ rel[0], box.poses[r], atol=1e-12)
    # the box really moves while held, and the hand moves before and after
    assert np.linalg.norm(box.positions[r] - box.positions[g]) > 0.05
    assert np.linalg.norm(hand.keypoints[0, WRIST] - hand.keypoints[g, WRIST]) > 0.1
    # box on the table (centre at half height) at pick and place
    h = demo.provenance["parameters"]["object_size"][2]
    assert box.positions[0, 2] == pytest.approx(h / 2) and box.positions[-1, 2] == pytest.approx(h / 2)


@pytest.mark.parametrize("kw", VARIANTS)
def test_hand_shapes_are_the_real_frames(kw):
    demo = generate_pick_and_place(1, **kw)
    kp = demo.hands[0].keypoints
    real = real_hand_shapes()
    g = demo.provenance["grasp_frame"]
    grasp_frame = REAL_FRAMES[kw.get("grasp", "whole_hand")]
    assert demo.provenance["real_frames"] == {"open": REAL_FRAMES["open"], "grasp": grasp_frame}
    # rigid placement (and mirroring for the left hand) keeps every pairwise distance
    np.testing.assert_allclose(pairwise(kp[0]), pairwise(real[REAL_FRAMES["open"]]), atol=1e-12)
    np.testing.assert_allclose(pairwise(kp[g + 3]), pairwise(real[grasp_frame]), atol=1e-12)
    # keypoints are the real shape placed at the wrist pose
    local = transform_points(invert_pose(demo.hands[0].wrist_pose[g]), kp[g])
    if demo.hands[0].side == "left":
        local[:, 1] *= -1
    np.testing.assert_allclose(local, real[grasp_frame], atol=1e-12)


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("speed", [1.0, 2.5])
def test_reachable_and_canonicalizable(seed, speed):
    demo = generate_pick_and_place(seed, speed=speed)
    canon, frame = rwsdk.canonicalize(demo)
    assert frame.method == "approach" and frame.object == "box" and frame.dominant_hand == "right"
    p = canon.objects[0].positions
    assert np.linalg.norm(p, axis=1).max() < 0.2
    assert np.linalg.norm(p - p[0], axis=1).max() < 0.35
    assert (demo.hands[0].keypoints[..., 2] > 0.0).all()  # the hand stays above the table
    # the known grasp frames survive canonicalization
    assert [(s.label, s.start, s.end) for s in canon.segments] == [(s.label, s.start, s.end) for s in demo.segments]


def test_determinism_variants_and_timing():
    a, b = generate_pick_and_place(5), generate_pick_and_place(5)
    np.testing.assert_array_equal(a.hands[0].keypoints, b.hands[0].keypoints)
    np.testing.assert_array_equal(a.objects[0].poses, b.objects[0].poses)
    c = generate_pick_and_place(6)
    assert np.linalg.norm(c.objects[0].positions[0] - a.objects[0].positions[0]) > 0.01
    assert c.provenance["phase_bounds_s"] != a.provenance["phase_bounds_s"]  # timing varies by seed too
    fast = generate_pick_and_place(5, speed=2.5)
    assert fast.duration == pytest.approx(a.duration / 2.5, abs=1.0 / 30)
    sized = generate_pick_and_place(5, duration=6.0, fps=50.0)
    assert sized.duration == pytest.approx(6.0, abs=0.02) and sized.fps == pytest.approx(50.0)
    off = generate_pick_and_place(5, place_offset=(0.1, -0.05), lift_height=0.08)
    d = off.objects[0].positions[-1] - off.objects[0].positions[0]
    np.testing.assert_allclose(d, [0.1, -0.05, 0.0], atol=1e-12)
    noisy = generate_pick_and_place(5, keypoint_noise=0.003)
    assert 0.002 < np.std(noisy.hands[0].keypoints - a.hands[0].keypoints) < 0.004


def test_provenance_mesh_and_native_roundtrip(tmp_path):
    demo = load_sample()
    prov = demo.provenance
    assert prov["synthetic"] is True and prov["generator"] == "rwsdk.synthetic.generate_pick_and_place" and prov["seed"] == 0
    assert prov["parameters"]["side"] == "right" and "real_source" in prov
    box = demo.objects[0]
    assert box.tags == ("box",)
    np.testing.assert_allclose(box.load_mesh().extents, prov["parameters"]["object_size"], atol=1e-12)
    rwsdk.save(demo, tmp_path / "s.npz")
    back = rwsdk.load(tmp_path / "s.npz")
    np.testing.assert_array_equal(back.objects[0].poses, box.poses)
    assert back.provenance["grasp_frame"] == prov["grasp_frame"]
    assert load_sample("pick_and_place_fast").num_frames < demo.num_frames
    assert load_sample("pinch_and_place").provenance["gesture"] == "finger_only"


@pytest.mark.parametrize(
    "kw",
    [
        {"side": "up"},
        {"grasp": "claw"},
        {"fps": 0.0},
        {"speed": -1.0},
        {"duration": float("nan")},
        {"object_size": (0.05, 0.05)},
        {"object_size": (0.05, 0.05, -0.1)},
        {"place_offset": (0.1,)},
        {"keypoint_noise": -0.01},
    ],
    ids=lambda kw: next(iter(kw)),
)
def test_bad_parameters_raise_typed_errors(kw):
    with pytest.raises(errors.ValidationError):
        generate_pick_and_place(0, **kw)


def test_unknown_sample_name():
    with pytest.raises(errors.ValidationError, match="pick_and_place"):
        load_sample("nope")
