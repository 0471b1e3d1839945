"""Penetration resolver on demos with penetration inserted on purpose, and on real HOT3D frames without contact."""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
from rwsdk_physical.hand_spheres import hand_spheres
from rwsdk_physical.resolver import PenetrationResolver

import rwsdk
from rwsdk.core import HandTrack
from rwsdk.errors import ValidationError

HOT3D = Path(__file__).resolve().parents[3] / "tests" / "data" / "hot3d" / "P0003_c701bd11"
WINDOW = range(4, 26)  # approach frames of the synthetic demo: the hand is clear of the box there


def _profile(depth: float) -> np.ndarray:
    """(len(WINDOW),) [m] inserted penetration: a 4-frame ramp up, a plateau at ``depth``, a ramp down."""
    n = len(WINDOW)
    ramp = np.minimum(1.0, np.minimum(np.arange(1, n + 1), np.arange(n, 0, -1)) / 5.0)
    return depth * ramp


def _cuboid(box) -> tuple[np.ndarray, np.ndarray]:
    """(centre, half extents) (3,) each [m] of the synthetic box in its own frame: its mesh is exactly the
    cuboid of its bounds (8 vertices, every one a corner), checked here."""
    mesh = box.load_mesh()
    lo, hi = mesh.bounds
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    assert len(mesh.vertices) == 8 and all(np.abs(corners - v).sum(axis=1).min() < 1e-12 for v in mesh.vertices)
    return 0.5 * (lo + hi), 0.5 * (hi - lo)


def _depths(box, t: int, keypoints: np.ndarray) -> np.ndarray:
    """(S,) [m] penetration of each hand sphere into the box at frame ``t`` (negative: clearance), analytically
    and independently of the resolver's mesh queries: the signed distance of a point p to a cuboid (centre c,
    half extents h, box frame) is |max(q, 0)| + min(max_i q_i, 0), q = |p - c| - h; depth = radius - that."""
    c, h = _cuboid(box)
    centres, radii = hand_spheres(keypoints)
    T = box.poses[t]
    q = np.abs((centres - T[:3, 3]) @ T[:3, :3] - c) - h
    sdf = np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)
    return radii - sdf


def _penetrating_demo(seed: int, depth: float) -> tuple[rwsdk.HOIDemo, np.ndarray, np.ndarray]:
    """The synthetic demo with the hand pushed into the box on WINDOW frames so that its deepest
    sphere sinks ``_profile(depth)`` below the face it was closest to. Returns the demo, the depths and the
    (W, 3) translation of a known feasible fix (pulling the hand back along the push until contact)."""
    demo = rwsdk.generate_pick_and_place(seed=seed)
    hand, box = demo.hands[0], demo.objects[0]
    kp, wp, prof = hand.keypoints.copy(), hand.wrist_pose.copy(), _profile(depth)
    undo = np.zeros((len(prof), 3))
    for i, t in enumerate(WINDOW):
        c, _ = hand_spheres(kp[t])
        closest = c[np.argmax(_depths(box, t, kp[t]))]
        span = np.linalg.norm(closest - box.poses[t][:3, 3])
        n = (closest - box.poses[t][:3, 3]) / span  # push the closest sphere towards the box centre

        def depth(s: float, t: int = t, n: np.ndarray = n) -> float:
            return float(_depths(box, t, kp[t] - s * n).max())

        grid = np.linspace(0.0, span, 30)  # first bracket where the depth reaches prof[i]
        j = next(j for j in range(1, len(grid)) if depth(grid[j]) >= prof[i])
        lo, hi = grid[j - 1], grid[j]
        for _ in range(16):  # bisection: the deepest sphere sinks prof[i]
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if depth(mid) < prof[i] else (lo, mid)
        j0 = next(j for j in range(1, len(grid)) if depth(grid[j]) > 0.0)  # first contact along the push
        a, b = grid[j0 - 1], grid[j0]
        for _ in range(16):
            mid = 0.5 * (a + b)
            a, b = (mid, b) if depth(mid) <= 0.0 else (a, mid)
        undo[i] = (lo - a) * n  # pulling back this far along n is a known feasible fix
        kp[t] -= lo * n
        wp[t, :3, 3] -= lo * n
    moved = HandTrack(**{**{f.name: getattr(hand, f.name) for f in fields(HandTrack)}, "keypoints": kp, "wrist_pose": wp})
    return demo.replace(hands=(moved,)), prof, undo


@pytest.mark.parametrize("seed,depth", [(0, 0.005), (3, 0.012), (7, 0.020)])
def test_physical_inserted_penetration_is_removed(seed: int, depth: float) -> None:
    demo, prof, undo = _penetrating_demo(seed, depth)
    rep = PenetrationResolver().estimate(demo)
    w = np.array(WINDOW)
    before, after = rep.depth_before_max[w, 0], rep.depth_after_max[w, 0]
    np.testing.assert_allclose(before, prof, atol=2e-4)  # the inserted depth is what the resolver measures
    resolved = rep.demo.hands[0].keypoints
    truth = np.array([_depths(demo.objects[0], t, resolved[t]).max() for t in w])  # analytic, not the resolver's
    assert truth.max() <= 1e-3, truth.max()
    np.testing.assert_allclose(after, np.maximum(truth, 0.0), atol=2e-4)  # and the resolver reports it
    # displacement close to the minimal one: at least the depth (distance is 1-Lipschitz), at most the known fix
    moved = rep.translation_norm[w, 0]
    assert np.all(moved >= before - after - 1e-9)
    assert np.all(moved <= np.linalg.norm(undo, axis=1) + 3.5e-3)  # measured worst excess: 3.0 mm
    assert rep.rotation_angle[w, 0].max() <= 1e-9  # translation alone sufficed on a flat face
    # no new jumps: the resolved wrist path steps no farther between frames than the penetrating input did
    span = slice(w[0] - 1, w[-1] + 2)
    step_in = np.linalg.norm(np.diff(demo.hands[0].keypoints[span, 0], axis=0), axis=1)
    step_out = np.linalg.norm(np.diff(rep.demo.hands[0].keypoints[span, 0], axis=0), axis=1)
    assert step_out.max() <= step_in.max() + 1e-3
    if seed == 0:  # one face involved: the correction is as smooth as the known fix (corner cases may switch faces)
        jumps = np.linalg.norm(np.diff(rep.translation[span, 0], axis=0), axis=1)
        fix_jumps = np.linalg.norm(np.diff(np.vstack([np.zeros(3), undo, np.zeros(3)]), axis=0), axis=1)
        assert jumps.max() <= fix_jumps.max() + 1e-3, (jumps.max(), fix_jumps.max())
    # frames outside the window without penetration (the approach, the end of the demo) are untouched, bit for bit
    out = np.setdiff1d(np.nonzero(rep.depth_before_max[:, 0] <= 5e-4)[0], w)
    assert len(out) >= 15
    hand0, hand1 = demo.hands[0], rep.demo.hands[0]
    assert np.array_equal(hand1.keypoints[out], hand0.keypoints[out]) and not rep.changed[out, 0].any()
    # motion is rigid: bone lengths unchanged; wrist pose moved with the keypoints
    b0 = np.linalg.norm(np.diff(hand0.keypoints[w], axis=1), axis=2)
    b1 = np.linalg.norm(np.diff(hand1.keypoints[w], axis=1), axis=2)
    np.testing.assert_allclose(b1, b0, atol=1e-12)
    np.testing.assert_allclose(hand1.wrist_pose[w, :3, 3] - hand0.wrist_pose[w, :3, 3], rep.translation[w, 0], atol=1e-12)


def test_physical_rotation_stage_takes_over_when_translation_is_bounded() -> None:
    demo, prof, _ = _penetrating_demo(3, 0.010)
    rep = PenetrationResolver().estimate(demo, max_translation=0.004)
    w = np.array(WINDOW)
    plateau = w[prof >= 0.009]
    assert rep.translation_norm[plateau, 0].max() <= 0.004 * np.sqrt(3) + 1e-9
    assert rep.rotation_angle[plateau, 0].min() > 0.01  # [rad] the rotation did the rest
    assert rep.depth_after_max[plateau, 0].max() <= 1e-3
    resolved = rep.demo.hands[0].keypoints
    assert max(_depths(demo.objects[0], t, resolved[t]).max() for t in plateau) <= 1e-3  # analytic reference


def test_physical_invalid_frames_stay_invalid() -> None:
    demo, _, _ = _penetrating_demo(0, 0.010)
    hand = demo.hands[0]
    valid, kp = hand.valid.copy(), hand.keypoints.copy()
    valid[[12, 13, 20]] = False
    kp[[12, 13, 20]] = np.nan
    wp = hand.wrist_pose.copy()
    wp[[12, 13, 20]] = np.nan
    gappy = HandTrack(
        **{
            **{f.name: getattr(hand, f.name) for f in fields(HandTrack)},
            "valid": valid,
            "keypoints": kp,
            "wrist_pose": wp,
            "confidence": None,
        }
    )
    rep = PenetrationResolver().estimate(demo.replace(hands=(gappy,)))
    out = rep.demo.hands[0]
    assert not out.valid[[12, 13, 20]].any() and np.isnan(out.keypoints[[12, 13, 20]]).all()
    assert np.isnan(rep.depth_before_max[[12, 13, 20], 0]).all() and not rep.changed[[12, 13, 20], 0].any()
    assert rep.depth_after_max[[11, 14, 19, 21], 0].max() <= 1e-3 and rep.depth_before_max[[11, 14, 19, 21], 0].min() >= 0.009
    box = demo.objects[0]  # the same by the analytic reference
    assert min(_depths(box, t, gappy.keypoints[t]).max() for t in (11, 14, 19, 21)) >= 0.009
    assert max(_depths(box, t, out.keypoints[t]).max() for t in (11, 14, 19, 21)) <= 1e-3


def test_physical_hot3d_without_contact_is_unchanged() -> None:
    if not HOT3D.is_dir():
        pytest.skip(f"HOT3D excerpt missing at {HOT3D}")
    demo = rwsdk.load_demo(HOT3D, reader="hot3d")
    assert sum(o.mesh is not None for o in demo.objects) >= 2
    rep = PenetrationResolver().estimate(demo)
    assert rep.sides == ("left", "right") and not rep.changed.any()
    valid = np.stack([h.valid for h in demo.hands], axis=1)
    assert np.all(rep.depth_before_max[valid] == 0.0) and np.isnan(rep.depth_before_max[~valid]).all()
    for h0, h1 in zip(demo.hands, rep.demo.hands):
        np.testing.assert_array_equal(h1.keypoints, h0.keypoints)
        np.testing.assert_array_equal(h1.wrist_pose, h0.wrist_pose)


def test_physical_resolver_typed_errors() -> None:
    with pytest.raises(ValidationError, match="HOIDemo"):
        PenetrationResolver().estimate({"hands": []})
    with pytest.raises(ValidationError, match="weight"):
        PenetrationResolver().estimate(rwsdk.generate_pick_and_place(seed=0), weight=2.0)
