"""Hand-object interaction through whole-body retargeting: contacts from the data, the object in the robot's
world (scale policy), the compiled contact / non-penetration rows, and the interaction metrics.

The carry takes are built here: the bundled CMU SMPL-H walk with its hands moved onto the sides of a box held
in front of the pelvis (a synthetic two-handed carry; no OMOMO data is copied). The OMOMO test runs only when
the real take is on this machine (/work/shared).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
from rwsdk_readers.smplh import SMPLH_JOINT_NAMES

import rwsdk
from rwsdk.embodiments.humanoid.interaction import ObjectGeometry, hysteresis, place_object

from humanoid_helpers import embodiment

SAMPLE = Path(__file__).parent / "data" / "smplh_from_cmu" / "131_01_smplh_joints.npz"
OMOMO = Path("/work/shared/data/body_omomo")
HALF = 0.2  # [m] half the box's width


def _carry_joints(frames: int) -> tuple[np.ndarray, np.ndarray, float]:
    """SMPL-H joints (T, 52, 3) of the walk with both hands on a 0.4 m box carried in front, the box poses, fps."""
    with np.load(SAMPLE) as z:
        joints = z["joints"][:frames].astype(float).copy()
        fps = float(z["fps"])
    ix = SMPLH_JOINT_NAMES.index
    y = joints[:, ix("left_hip")] - joints[:, ix("right_hip")]
    y[:, 2] = 0.0
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    zz = np.broadcast_to([0.0, 0.0, 1.0], y.shape)
    x = np.cross(y, zz)
    centre = joints[:, ix("pelvis")] + 0.4 * x + 0.1 * zz
    poses = np.tile(np.eye(4), (frames, 1, 1))
    poses[:, :3, :3] = np.stack([x, y, zz], axis=-1)
    poses[:, :3, 3] = centre
    for side, sign in (("left", 1.0), ("right", -1.0)):
        wrist = centre + sign * (HALF + 0.05) * y - 0.08 * x  # the wrist 5 cm off the side, the palm on it
        shoulder = joints[:, ix(f"{side}_shoulder")]
        joints[:, ix(f"{side}_elbow")] = 0.5 * (shoulder + wrist) - 0.12 * zz + sign * 0.05 * y
        joints[:, ix(f"{side}_wrist")] = wrist
        for f in ("index", "middle", "pinky", "ring", "thumb"):
            for k in (1, 2, 3):
                joints[:, ix(f"{side}_{f}{k}")] = wrist + (0.04 + 0.025 * k) * x - sign * 0.045 * y
    return joints, poses, fps


def carry_take(tmp_path: Path, frames: int = 60, box: float = 2 * HALF) -> rwsdk.HOIDemo:
    joints, poses, fps = _carry_joints(frames)
    np.savez(tmp_path / "carry.npz", joints=joints, fps=fps, object_poses=poses, object_name=np.array("box"))
    trimesh.creation.box((box, box, box)).export(tmp_path / "box.obj")
    demo = rwsdk.load_demo(tmp_path / "carry.npz")
    b = demo.objects[0]
    demo = demo.replace(objects=(rwsdk.ObjectTrack(b.name, b.timestamps, b.poses, mesh=tmp_path / "box.obj"),))
    return rwsdk.canonicalize(demo)[0]


def test_hysteresis_enters_below_on_and_leaves_above_off() -> None:
    d = np.array([0.1, 0.04, 0.02, 0.04, 0.045, 0.06, 0.02, 0.02, 0.02, 0.02, 0.02, 0.2])
    got = hysteresis(d, 0.03, 0.05, min_frames=3, gap=1)
    np.testing.assert_array_equal(got, [0, 0, 1, 1, 1, 0, 1, 1, 1, 1, 1, 0])
    short = hysteresis(d, 0.03, 0.05, min_frames=4, gap=1)
    assert not short[2:5].any() and short[6:11].all()  # the 3-frame run is dropped


def test_geometry_signed_distance_on_a_box() -> None:
    g = ObjectGeometry.of(trimesh.creation.box((0.4, 0.4, 0.4)))
    assert len(g.planes) == 6
    d = g.signed_distance(np.array([[0.3, 0.0, 0.0], [0.0, 0.0, 0.1], [0.2, 0.0, 0.0]]))
    np.testing.assert_allclose(d, [0.1, -0.1, 0.0], atol=1e-9)
    far = np.array([[0.4, 0.4, 0.0], [0.22, 0.0, 0.0], [0.0, 0.05, 0.0]])  # off a corner edge, near a face, inside
    np.testing.assert_allclose(g.signed_distance(far), [np.hypot(0.2, 0.2), 0.02, -0.15], atol=1e-9)
    # with a reach the far point is not queried: its hull-plane bound (0.2 < 0.283) stands in; the others are exact
    np.testing.assert_allclose(g.signed_distance(far, reach=0.05), [0.2, 0.02, -0.15], atol=1e-9)


def test_a_resting_object_stays_still_and_follows_the_robot_hands_when_lifted() -> None:
    T = 60
    poses = np.tile(np.eye(4), (T, 1, 1))
    poses[:, 2, 3] = 0.2
    lift = np.clip((np.arange(T) - 20) / 20, 0, 1)
    poses[:, 2, 3] += 0.8 * lift  # lifted by 0.8 m over frames 20-40
    poses[:, 0, 3] = 0.5 + 0.02 * np.clip(np.arange(T) - 20, 0, None)  # then carried forward
    human = np.stack([poses[:, :3, 3] + [0, 0.25, 0], poses[:, :3, 3] - [0, 0.25, 0]], axis=1)
    robot = 0.7 * human  # a smaller robot: hands 0.7 x as far from the origin
    contact = np.zeros((2, T), bool)
    contact[:, 15:] = True
    out = place_object(poses, human, robot, contact, 0.0, 1.0, 0.7)
    # still until it is lifted (resting: z kept)
    np.testing.assert_allclose(out[:21, :3, 3], np.broadcast_to(out[0, :3, 3], (21, 3)))
    assert out[0, 2, 3] == pytest.approx(0.2)
    mid = robot.mean(axis=1)
    np.testing.assert_allclose(out[45:, :3, 3], mid[45:], atol=1e-9)  # lifted: carried where the robot's hands are
    step = np.linalg.norm(np.diff(out[:, :3, 3], axis=0), axis=1)
    step_h = np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1)
    assert step.max() <= step_h.max() + 1e-9  # no jump larger than the human's
    np.testing.assert_allclose(out[:, :3, :3], poses[:, :3, :3])
    scaled = place_object(poses, human, robot, contact, 0.0, 0.5, 0.7)
    assert scaled[0, 2, 3] == pytest.approx(0.1)  # "robot": the resting height scaled about the floor


def test_g1_hands_stay_on_the_carried_box(tmp_path: Path) -> None:
    demo = carry_take(tmp_path)
    emb = embodiment("g1")
    traj = emb.retarget(demo)
    inter = traj.metadata["humanoid_metrics"]["interaction"]["box"]
    assert min(inter["contact_frames"]) >= 50  # the hands are on the box from the data, nearly every frame
    assert inter["within_2cm_fraction"] >= 0.9
    assert inter["max_penetration_m"] <= 0.01
    assert inter["object_step_max_m"] <= inter["human_object_step_max_m"] + 1e-6
    box = traj.objects[0]
    assert box.scale == 1.0 and np.isfinite(box.poses).all()
    from rwsdk.embodiments.humanoid.model import configurations

    hm = emb.model
    import pinocchio as pin

    q = configurations(hm, traj.q)
    t = 30
    pin.framesForwardKinematics(hm.model, hm.data, q[t])
    hands = np.array([hm.data.oMf[i].translation for i in hm.hand_ids])
    local = (hands - box.poses[t, :3, 3]) @ box.poses[t, :3, :3]
    assert np.abs(local[:, 1]).min() > HALF  # both hands outside the box's sides, on either side
    assert local[0, 1] > 0 > local[1, 1]
    # without the interaction rows the same solve misses the box: the term is what keeps the hands on it
    off = emb.retarget(demo, contact_weight=0.0, penetration_weight=0.0)
    miss = off.metadata["humanoid_metrics"]["interaction"]["box"]
    assert miss["within_2cm_fraction"] < 0.5 * inter["within_2cm_fraction"]
    m, m_off = traj.metadata["humanoid_metrics"], off.metadata["humanoid_metrics"]
    assert m["foot_sliding_m_per_contact_frame"] <= max(2 * m_off["foot_sliding_m_per_contact_frame"], 1e-4)
    assert m["max_ground_penetration_m"] <= 0.002


def _box_distance(local: np.ndarray, half: float) -> np.ndarray:
    """Signed distance of points (N, 3) to the surface of an axis-aligned cube of half-size ``half`` at the origin."""
    q = np.abs(local) - half
    return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)


def test_g1_hands_fingers_close_on_the_carried_box(tmp_path: Path) -> None:
    import pinocchio as pin

    from rwsdk.embodiments.humanoid.model import configurations

    demo = carry_take(tmp_path)
    emb = embodiment("g1_hands")
    traj = emb.retarget(demo)
    opened = emb.retarget(demo, grip=False)
    hands = {s: [traj.joint_names.index(j) for j in traj.metadata["hands"][s]["columns"]] for s in ("left", "right")}
    fingers = hands["left"] + hands["right"]
    body = [i for i in range(traj.q.shape[1]) if i not in fingers]
    np.testing.assert_array_equal(traj.q[:, body], opened.q[:, body])  # the body solve is untouched
    np.testing.assert_allclose(opened.q[:, fingers], np.broadcast_to(emb.model.q_home[7:][fingers], (60, 14)))  # open
    box = traj.objects[0]
    hm = emb.model
    contact = traj.metadata["humanoid_metrics"]["interaction"]["box"]["contact_frames"]
    for i, s in enumerate(("left", "right")):
        g = traj.metadata["hands"][s]["grip"]
        assert g["frames"] == contact[i]
        assert g["tip_gap_mean_m"] <= 0.02 and g["tip_gap_mean_m"] <= 0.6 * g["tip_gap_open_mean_m"]
        assert g["points_penetration_max_m"] <= g["points_penetration_open_max_m"]
        assert g["tip_gap_solve_mean_m"] == g["tip_gap_mean_m"]  # closed in the body solve, returned as solved
        # the fingertips by FK against the cube itself (not the solver's hull distance), on a mid-carry frame
        tips = [p for p in emb.hands[s].embodiment.side_spec.points if p.is_tip]
        gaps = []
        for q_cols in (traj.q, opened.q):
            pin.framesForwardKinematics(hm.model, hm.data, configurations(hm, q_cols)[30])
            world = np.array([hm.data.oMf[hm.model.getFrameId(p.frame)].act(p.xyz) for p in tips])
            local = (world - box.poses[30, :3, 3]) @ box.poses[30, :3, :3]
            gaps.append(np.abs(_box_distance(local, HALF) - np.array([p.radius for p in tips])).mean())
        assert gaps[0] < 0.02 and gaps[1] > gaps[0] + 0.005, (s, gaps)
    inter = traj.metadata["humanoid_metrics"]["interaction"]["box"]
    # every finger point counted: out of the box with the fingers closed, deep inside it with them open
    assert inter["finger_penetration_max_m"] <= 0.01 and inter["max_penetration_all_m"] <= 0.01
    assert opened.metadata["humanoid_metrics"]["interaction"]["box"]["finger_penetration_max_m"] > 0.02
    with pytest.raises(rwsdk.errors.ValidationError, match="grip"):
        emb.retarget(demo, grip="yes")


def test_object_scale_robot_scales_the_box(tmp_path: Path) -> None:
    demo = carry_take(tmp_path, frames=30)
    traj = embodiment("g1").retarget(demo, object_scale="robot")
    leg = traj.metadata["scales"]["leg"]
    assert traj.objects[0].scale == pytest.approx(leg) and leg < 0.9
    assert traj.metadata["humanoid_metrics"]["interaction"]["box"]["object_scale"] == pytest.approx(leg)
    with pytest.raises(rwsdk.errors.ValidationError, match="object_scale"):
        embodiment("g1").retarget(demo, object_scale="huge")


def test_an_object_without_a_mesh_is_carried_without_contact(tmp_path: Path) -> None:
    demo = carry_take(tmp_path, frames=30)
    b = demo.objects[0]
    bare = demo.replace(objects=(rwsdk.ObjectTrack(b.name, b.timestamps, b.poses),))
    with pytest.warns(UserWarning, match="has no mesh"):
        traj = embodiment("g1").retarget(bare)
    assert "box" not in traj.metadata["humanoid_metrics"].get("interaction", {})  # no contact kept, no metrics
    (box,) = traj.objects
    assert box.mesh is None and np.isfinite(box.poses).all()
    np.testing.assert_allclose(box.poses[:, :3, :3], b.poses[:, :3, :3], atol=1e-12)  # rotations are the human's
    assert not np.allclose(box.poses[:, :2, 3], b.poses[:, :2, 3], atol=0.05)  # moved into the smaller robot's world
    free = embodiment("g1").retarget(demo.replace(objects=()))
    np.testing.assert_array_equal(traj.q, free.q)  # no rows for it in the solve


@pytest.mark.skipif(not (OMOMO / "largebox.obj").is_file(), reason="the OMOMO take is not on this machine")
@pytest.mark.parametrize("rid", ["g1", "h1", "talos"])
def test_omomo_carry_meets_the_interaction_targets(rid: str) -> None:
    demo = rwsdk.load_demo(OMOMO / "omomo_sub10_largebox_049.npz", reader="smplh_joints")  # the mesh beside it
    traj = embodiment(rid).retarget(rwsdk.canonicalize(demo)[0])
    m = traj.metadata["humanoid_metrics"]
    inter = m["interaction"]["largebox"]
    assert min(inter["contact_frames"]) > 100
    assert inter["within_2cm_fraction"] >= 0.9
    assert inter["max_penetration_m"] <= 0.01
    # no jump: the box steps at most as far as the human's, times the robot's own scale where it is larger (a robot
    # with longer arms and legs moves the box it carries farther; G1 is smaller: the human's step itself)
    sc = traj.metadata["scales"]
    grow = max(1.0, sc["leg"], sc["left_wrist"], sc["right_wrist"])
    assert inter["object_step_max_m"] <= grow * inter["human_object_step_max_m"] + 1e-6
    assert m["foot_sliding_m_per_contact_frame"] <= 0.001 and m["max_ground_penetration_m"] <= 0.002
    (box,) = traj.objects
    assert box.mesh is not None and np.isfinite(box.poses).all() and box.poses[:, 2, 3].max() > 1.0  # lifted


def test_interaction_rows_match_finite_differences() -> None:
    import pinocchio as pin

    from rwsdk.embodiments.humanoid.flat import to_state
    from rwsdk.embodiments.humanoid.kernels import stack
    from rwsdk.embodiments.humanoid.model import frame_positions
    from rwsdk.embodiments.humanoid.solver import FrameObjects, FrameTargets, WholeBodyIK
    from rwsdk.kinematics.rotation_kernels import exp3

    emb = embodiment("g1")
    hm = emb.model
    names = [p.human for p in emb.spec.body_map]
    arm = tuple(names.index(n) for n in ("left_wrist", "right_wrist", "left_elbow", "right_elbow"))
    ik = WholeBodyIK(hm, emb.solver_weights(), None, arm)
    q = hm.q_home.copy()
    hands = frame_positions(hm, q, hm.hand_ids)
    box = ObjectGeometry.of(trimesh.creation.box((0.3, 0.3, 0.3)))
    R = pin.exp3(np.array([0.1, -0.2, 0.3]))
    p = hands[0] + np.array([0.02, 0.05, -0.03])  # the left hand sphere deep inside the box
    fo = FrameObjects(hands + np.array([[0.05, 0.0, 0.0], [0.0, -0.05, 0.02]]), np.array([True, True]), R[None], p[None],
                      box.planes, np.array([[0, len(box.planes)]]))  # fmt: skip
    K = len(hm.point_ids)
    t = FrameTargets(frame_positions(hm, q, hm.point_ids), np.ones(K), None, None, (None, None), objects=fo)
    e0, J, _, _ = ik.stack(q, t)
    e_none, _, _, _ = ik.stack(q, FrameTargets(t.points, t.weights, None, None, (None, None)))
    assert len(e0) - len(e_none) >= 7  # 6 contact rows and at least the penetrating hand sphere
    s0, R0, qj = to_state(q)
    h = 1e-7
    for i in range(hm.model.nv):
        dv = np.zeros(hm.model.nv)
        dv[i] = h
        e1, _, _, _ = stack(s0 + dv[:3], exp3(dv[3:6]) @ R0, qj + dv[6:], *ik._args(t), ik._W)
        np.testing.assert_allclose((e1 - e0) / h, J[:, i], atol=2e-4 * max(1.0, np.abs(J[:, i]).max()))


def test_interaction_table_errors_name_the_key(tmp_path: Path) -> None:
    from rwsdk.embodiments.spec import load_spec
    from rwsdk.errors import FileFormatError

    from humanoid_helpers import edited_robot_dir

    d = edited_robot_dir(tmp_path / "a", "g1", 'object_scale = "keep"', 'object_scale = "huge"')
    with pytest.raises(FileFormatError, match=r"\[interaction\].object_scale"):
        load_spec(d)
    d = edited_robot_dir(tmp_path / "b", "g1", "radius = 0.025 }", "radius = -1.0 }")
    with pytest.raises(FileFormatError, match=r"left_hand.radius"):
        load_spec(d)
    spec = load_spec(edited_robot_dir(tmp_path / "c", "g1", 'object_scale = "keep"', 'object_scale = "robot"'))
    assert spec.object_scale == "robot" and spec.hand_point("left").radius == pytest.approx(0.025)
