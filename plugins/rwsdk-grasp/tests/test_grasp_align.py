"""Object-aware grasp refinements: closing across the narrowest width, straight approach through a pre-grasp."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from rwsdk_grasp import RobowheelGrasp
from rwsdk_grasp.align import closing_direction, width
from scipy.spatial.transform import Rotation

import rwsdk
from rwsdk import errors
from rwsdk.core import GraspAction

REFINED = {"align_closing": True, "approach_straight": True}  # the robowheel_grasp refinements under test


def _demo(seed: int = 2, grasp: str = "whole_hand"):
    return rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=seed, grasp=grasp))[0]


def _first_hold(g: GraspAction) -> int:
    return next(s for s in g.segments if s.label == "hold").start


def test_width_and_the_nearest_narrow_direction_of_a_box() -> None:
    box = np.asarray(trimesh.creation.box((0.05, 0.07, 0.08)).vertices)
    assert width(box, np.eye(3)) == pytest.approx([0.05, 0.07, 0.08])
    closing = Rotation.from_euler("z", 30, degrees=True).apply([1.0, 0.0, 0.0])  # 30 deg off the 5 cm faces
    d, why = closing_direction(box, closing, 0.03, np.deg2rad(75))
    assert why == "" and abs(d @ [1.0, 0.0, 0.0]) > np.cos(np.deg2rad(0.5))
    assert width(box, d[None])[0] == pytest.approx(0.05, abs=1e-4)
    # a sphere has no narrow direction, and a direction too far away is refused with the reason
    sphere = np.asarray(trimesh.creation.icosphere(subdivisions=3, radius=0.03).vertices)
    assert closing_direction(sphere, closing, 0.03, np.deg2rad(75)) == (None, "width varies by less than 3% over all directions")
    d, why = closing_direction(box, closing, 0.03, np.deg2rad(10))
    assert d is None and "deg away" in why


def test_align_closing_turns_the_grasp_onto_the_box_faces() -> None:
    demo = _demo(2)
    raw = RobowheelGrasp().estimate(demo)
    g = RobowheelGrasp().estimate(demo, align_closing=True)
    (rec,) = g.metadata["closing_alignment"]
    k = _first_hold(g)
    box = demo.objects[0].poses[k, :3, :3]
    y_raw, y = box.T @ raw.ee_poses[k, :3, 1], box.T @ g.ee_poses[k, :3, 1]
    assert np.abs(y_raw).max() < np.cos(np.deg2rad(20))  # the human closes 20+ deg off every face here
    assert np.abs(y).max() > np.cos(np.deg2rad(1))  # the gripper now closes along a face normal
    assert rec["width_after_m"] == pytest.approx(0.05, abs=1e-3) and rec["width_before_m"] > 0.06
    assert np.degrees(Rotation.from_matrix(raw.ee_poses[k, :3, :3].T @ g.ee_poses[k, :3, :3]).magnitude()) == pytest.approx(
        rec["angle_deg"], abs=0.1
    )
    np.testing.assert_allclose(g.ee_poses[:, :3, 3], raw.ee_poses[:, :3, 3])  # turned about the TCP: positions kept
    np.testing.assert_allclose(g.ee_poses[:5], raw.ee_poses[:5])  # far from the grasp: untouched
    assert "closing_alignment" not in raw.metadata  # off by default


def test_straight_approach_comes_in_along_the_approach_axis() -> None:
    demo = _demo(601, "finger_only")
    raw = RobowheelGrasp().estimate(demo)
    g = RobowheelGrasp().estimate(demo, approach_straight=True)
    (rec,) = g.metadata["approach"]
    kc, obj = rec["grasp_frame"], demo.objects[0]
    grasp = g.ee_poses[kc]
    np.testing.assert_allclose(grasp, raw.ee_poses[kc])  # the grasp itself is the human's
    offsets = []
    for k in range(kc - 1, kc - 10, -1):  # the frames just before it: on the line through it along the approach axis
        r = g.ee_poses[k, :3, 3] - grasp[:3, 3]
        offsets.append(np.linalg.norm(r - (r @ grasp[:3, 2]) * grasp[:3, 2]))
        assert r @ grasp[:3, 2] < 0.0  # behind the grasp, i.e. above the object
    raw_r = raw.ee_poses[kc - 5, :3, 3] - grasp[:3, 3]
    assert max(offsets) < 1e-6 and np.linalg.norm(raw_r - (raw_r @ grasp[:3, 2]) * grasp[:3, 2]) > 0.02
    np.testing.assert_allclose(g.ee_poses[:, :3, :3], raw.ee_poses[:, :3, :3])  # orientation unchanged
    steps = np.linalg.norm(np.diff(g.ee_poses[:, :3, 3], axis=0), axis=1)
    assert steps.max() < 0.03  # no jumps: blended in and out (30 fps)
    assert obj.valid.all() and rec["shift_max_m"] > 0.03


def test_refinement_options_are_checked() -> None:
    demo = _demo(2)
    with pytest.raises(errors.ValidationError, match="align_closing"):
        RobowheelGrasp().estimate(demo, align_closing="yes")
    with pytest.raises(errors.ValidationError, match="align_ramp"):
        RobowheelGrasp().estimate(demo, align_ramp=0.3)
    with pytest.raises(errors.ValidationError, match=r"0\.\.5 s"):
        RobowheelGrasp().estimate(demo, align_closing=True, align_ramp=9.0)
    with pytest.raises(errors.ValidationError, match="metadata"):
        GraspAction(side="right", timestamps=np.zeros(1), ee_poses=np.eye(4)[None], closure=np.zeros(1), metadata=[1])


def test_without_an_object_mesh_the_alignment_says_why() -> None:
    demo = _demo(2)
    box = demo.objects[0]
    bare = demo.replace(objects=(rwsdk.ObjectTrack(box.name, demo.timestamps, box.poses, box.valid),))
    g = RobowheelGrasp().estimate(bare, align_closing=True)
    assert g.metadata["closing_alignment"] == "not applied: object 'box' has no mesh"


def test_refined_pinch_is_held_by_the_simulated_gripper_where_the_raw_one_is_not() -> None:
    """Generated pinch demo 601 on the panda: the raw side-on approach sweeps a finger into the box and pushes it away
    before the fingers close; through a pre-grasp point and across the box faces the grasp holds (MuJoCo physics)."""
    sim = rwsdk.get_plugin("simulator", "mujoco")
    emb = rwsdk.get_embodiment("panda")
    demo = _demo(601, "finger_only")
    raw = sim.replay(emb, rwsdk.retarget(demo, emb, retime=True), demo)
    refined = sim.replay(emb, rwsdk.retarget(demo, emb, retime=True, estimator_options=REFINED), demo)
    assert not raw.success
    assert refined.success, refined.reason
    traj = rwsdk.retarget(demo, emb, estimator_options=REFINED)
    assert set(traj.metadata["grasp"]) == {"closing_alignment", "approach"}  # the arm records what the estimator did
