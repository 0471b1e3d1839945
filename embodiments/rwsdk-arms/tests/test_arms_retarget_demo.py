"""retarget(demo): the grasp estimator plugin on a synthetic pick-and-carry built from a real hand shape."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import rwsdk
from rwsdk.conventions import invert_pose, make_pose, pose_errors, transform_points
from rwsdk.core.smoothing import smooth_grasp
from rwsdk.embodiments.arm.embodiment import DEFAULT_FILTER
from rwsdk.errors import FrameMismatchError, PluginNotFoundError, ValidationError

from arms_helpers import embodiment

SHAPES = Path(__file__).parent / "data" / "mediapipe_right_hand" / "hand_shapes_8.npy"


def _palm_down_rotation(shape: np.ndarray) -> np.ndarray:
    """Wrist rotation (3, 3) putting the fingers along world +x and the palm normal (index x ring MCP) down."""
    f = shape[9] / np.linalg.norm(shape[9])
    n = np.cross(shape[5], shape[13])
    n = n - (n @ f) * f
    n /= np.linalg.norm(n)
    local = np.column_stack([f, n, np.cross(f, n)])
    world = np.column_stack([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], np.cross([1.0, 0.0, 0.0], [0.0, 0.0, -1.0])])
    return world @ local.T


def pick_and_carry(fps: float = 30.0) -> tuple[rwsdk.HOIDemo, slice]:
    """World-frame demo, 90 frames (synthetic motion, real hand shape): reach along +x, grasp, carry, release.

    Returns the demo and the frames during which the object moves rigidly with the hand.
    """
    T = 90
    shape = np.load(SHAPES)[0]
    t = np.arange(T) / fps
    obj = np.array([0.6, 0.2, 0.05])
    R = _palm_down_rotation(shape)
    palm = shape[[0, 5, 13]].mean(axis=0)
    grasp_at = obj - R @ palm + np.array([0.0, 0.0, 0.05])  # palm centre 5 cm above the object
    start = grasp_at + np.array([-0.35, 0.0, 0.12])
    s_reach = np.clip(np.arange(T) / 30.0, 0, 1)
    s_carry = np.clip((np.arange(T) - 40) / 30.0, 0, 1)
    wrist = start + (0.5 - 0.5 * np.cos(np.pi * s_reach))[:, None] * (grasp_at - start)
    wrist = wrist + (0.5 - 0.5 * np.cos(np.pi * s_carry))[:, None] * np.array([0.0, 0.1, 0.15])
    W = make_pose(np.tile(R, (T, 1, 1)), wrist)
    kp = transform_points(W, np.tile(shape, (T, 1, 1)))
    obj_poses = np.tile(make_pose(np.eye(3), obj), (T, 1, 1))
    hold = slice(40, 72)
    rel = invert_pose(W[hold.start]) @ obj_poses[hold.start]
    obj_poses[hold] = W[hold] @ rel
    obj_poses[hold.stop :] = obj_poses[hold.stop - 1]
    hand = rwsdk.HandTrack("right", t, kp, wrist_pose=W)
    box = rwsdk.ObjectTrack("box", t, obj_poses, tags=("box",))
    return rwsdk.HOIDemo(t, (hand,), (box,), provenance={"source": "rwsdk-arms test: synthetic pick-and-carry"}), hold


def v_frac(grasp: rwsdk.GraspAction) -> float:
    return float(np.mean(grasp.valid))


def _estimator_or_skip() -> None:
    try:
        rwsdk.get_plugin("estimator", "robowheel_grasp")
    except PluginNotFoundError:
        pytest.skip("the robowheel_grasp estimator (rwsdk-grasp) is not installed")


@pytest.mark.parametrize("rid", ["panda", "ur5e"])
def test_retarget_demo_reports_truthfully(rid: str) -> None:
    _estimator_or_skip()
    demo, hold = pick_and_carry()
    canon, _ = rwsdk.canonicalize(demo)
    arm = embodiment(rid)
    actions = rwsdk.canonical_actions(canon, hands=["right"], estimator_options=arm.grasp_options("robowheel_grasp"))
    traj = arm.retarget(actions, hand="right")
    grasp = rwsdk.get_plugin("estimator", "robowheel_grasp").estimate(canon, side="right")
    assert actions.provenance["grasp_estimators"]["right"]["distribution"] == "rwsdk-grasp"
    assert np.array_equal(actions.grasp("right", "test").ee_poses, grasp.ee_poses, equal_nan=True)
    assert traj.num_frames == len(demo.timestamps) and v_frac(grasp) > 0.9
    v = grasp.valid
    smoothed, record = smooth_grasp(grasp, DEFAULT_FILTER)  # the targets: the estimator's poses, filtered (recorded)
    assert traj.metadata["filter"] == record and record["name"] == "savgol_se3"
    np.testing.assert_allclose(traj.targets[v], smoothed.ee_poses[v], atol=1e-12)
    pos, rot = pose_errors(arm.model.fk_batch(traj.q[v, : arm.spec.dof]), smoothed.ee_poses[v])
    assert np.allclose(traj.pos_residual[v], pos) and np.allclose(traj.rot_residual[v], rot)
    assert np.array_equal(traj.converged[v], (pos < 1e-4) & (rot < 1e-3))
    assert not traj.limit_violation.any()
    assert traj.gripper[hold].max() > traj.gripper[:20].max()  # the gripper closes while the object moves
    assert traj.converged[hold].all()  # the anchored solve keeps grasp and carry on target


def test_retarget_refuses_a_world_frame_demo() -> None:
    _estimator_or_skip()
    demo, _ = pick_and_carry()
    world = rwsdk.CanonicalActions(demo, {}, {})
    with pytest.raises(FrameMismatchError, match="canonical"):
        embodiment("panda").retarget(world)


def test_retarget_takes_canonical_actions_not_a_demo() -> None:
    """The grasp estimator runs in the canonical-actions stage, never inside the arm: a demo is a typed error."""
    demo, _ = pick_and_carry()
    canon, _ = rwsdk.canonicalize(demo)
    with pytest.raises(ValidationError, match="canonical_actions"):
        embodiment("panda").retarget(canon)
    with pytest.raises(ValidationError, match="gripper actions of the left hand"):
        embodiment("panda").retarget(rwsdk.canonical_actions(canon, hands=["right"]), hand="left")


def test_rwsdk_retarget_records_the_canonical_actions_stage() -> None:
    _estimator_or_skip()
    demo, _ = pick_and_carry()
    traj = rwsdk.retarget(demo, "panda")
    stage = traj.metadata["canonical_actions"]
    assert stage["frame"] == "canonical" and stage["grasp_estimators"]["right"]["name"] == "robowheel_grasp"
    assert stage["grasp_estimators"]["right"]["options"] == {}


def test_unknown_estimator_is_a_typed_error() -> None:
    demo, _ = pick_and_carry()
    canon, _ = rwsdk.canonicalize(demo)
    with pytest.raises(PluginNotFoundError, match="no_such_estimator"):
        rwsdk.retarget(canon, embodiment("panda"), grasp_estimator="no_such_estimator")
