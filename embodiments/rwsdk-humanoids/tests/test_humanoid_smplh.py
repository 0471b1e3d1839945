"""SMPL-H-ordered (T, 52, 3) joint arrays as a body source (reader ``smplh_joints``) and retargeting them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rwsdk_readers.smplh import SMPLH_JOINT_NAMES, SmplhJointsReader

import rwsdk
from rwsdk.embodiments.humanoid.sources import match_joints
from rwsdk.embodiments.humanoid.spec import HUMAN_JOINTS
from rwsdk.errors import FileFormatError

from humanoid_helpers import embodiment

SAMPLE = Path(__file__).parent / "data" / "smplh_from_cmu" / "131_01_smplh_joints.npz"


def test_smplh_order_is_22_body_plus_15_per_hand() -> None:
    assert len(SMPLH_JOINT_NAMES) == 52 and len(set(SMPLH_JOINT_NAMES)) == 52
    assert SMPLH_JOINT_NAMES[:3] == ("pelvis", "left_hip", "right_hip") and SMPLH_JOINT_NAMES[21] == "right_wrist"
    assert SMPLH_JOINT_NAMES[22] == "left_index1" and SMPLH_JOINT_NAMES[37] == "right_index1"
    idx = match_joints(SMPLH_JOINT_NAMES, HUMAN_JOINTS)
    assert SMPLH_JOINT_NAMES[idx["left_toe"]] == "left_foot" and SMPLH_JOINT_NAMES[idx["left_ankle"]] == "left_ankle"
    assert SMPLH_JOINT_NAMES[idx["right_shoulder"]] == "right_shoulder"  # not the collar


def test_reader_is_found_by_sniffing_and_reads_the_sample() -> None:
    demo = rwsdk.load_demo(SAMPLE)
    assert demo.body.skeleton == "smplh" and demo.body.positions.shape == (249, 52, 3)
    np.testing.assert_allclose(np.diff(demo.timestamps), 1 / 30.00012, rtol=1e-6)
    bvh = rwsdk.load_demo(Path(__file__).resolve().parents[3] / "tests/data/bvh_cmu/131_01.bvh", reader="bvh").body
    np.testing.assert_allclose(demo.body.joint("left_knee"), bvh.joint("LeftKnee")[::4], atol=1e-6)


def test_y_up_file_is_converted(tmp_path: Path) -> None:
    rng = np.random.default_rng(2)
    j = rng.normal(size=(5, 52, 3))
    np.savez(tmp_path / "y.npz", joints=j, fps=50.0, up_axis="y")
    body = SmplhJointsReader().read(tmp_path / "y.npz").body
    np.testing.assert_allclose(body.positions[..., 2], j[..., 1])  # y up -> z up
    np.testing.assert_allclose(body.positions[..., 1], -j[..., 2])


@pytest.mark.parametrize(
    ("arrays", "message"),
    [({"joints": np.zeros((4, 24, 3)), "fps": 30.0}, "must be finite (T, 52, 3)"), ({"joints": np.zeros((4, 52, 3))}, "'fps'"),
     ({"joints": np.zeros((4, 52, 3)), "fps": -1.0}, "positive"), ({"fps": 30.0}, "no 'joints'")],
    ids=["shape", "no-fps", "neg-fps", "no-joints"],
)  # fmt: skip
def test_bad_file_names_the_problem(tmp_path: Path, arrays: dict, message: str) -> None:
    np.savez(tmp_path / "bad.npz", **arrays)
    with pytest.raises(FileFormatError, match=message.replace("(", r"\(").replace(")", r"\)")):
        SmplhJointsReader().read(tmp_path / "bad.npz")


def test_smplh_sample_retargets_to_g1_like_the_bvh() -> None:
    canon, _ = rwsdk.canonicalize(rwsdk.load_demo(SAMPLE))
    traj = embodiment("g1").retarget(canon)
    m = traj.metadata["humanoid_metrics"]
    assert traj.num_frames == 249
    assert m["keypoint_error_mean_m"] < 0.035
    assert m["foot_sliding_max_m"] < 0.005 and m["max_ground_penetration_m"] < 0.008
    assert min(m["contact_frames"]) > 80


def test_smplh_take_with_an_object_retargets_the_body(tmp_path: Path) -> None:
    """An HOI take: the same joints plus ``object_poses`` (a box carried at the right wrist from frame 100)."""
    with np.load(SAMPLE) as z:
        arrays = {k: z[k] for k in z.files}
    joints = arrays["joints"]
    wrist = joints[:, SMPLH_JOINT_NAMES.index("right_wrist")]
    poses = np.tile(np.eye(4), (len(joints), 1, 1))
    poses[:, :3, 3] = np.where(np.arange(len(joints))[:, None] < 100, wrist[100], wrist)
    path = tmp_path / "take.npz"
    np.savez(path, **arrays, object_poses=poses, object_name=np.array("box"))
    demo = rwsdk.load_demo(path)
    assert [o.name for o in demo.objects] == ["box"]
    canon, _ = rwsdk.canonicalize(demo)
    plain, _ = rwsdk.canonicalize(rwsdk.load_demo(SAMPLE))
    for rid in ("g1", "h1"):
        traj = embodiment(rid).retarget(canon)
        m = traj.metadata["humanoid_metrics"]
        assert traj.num_frames == len(joints)
        assert m["foot_sliding_max_m"] < 0.005 and m["max_ground_penetration_m"] < 0.008
        # the object changes the canonical frame's origin, not the retargeted motion
        ref = embodiment(rid).retarget(plain).metadata["humanoid_metrics"]
        assert m["keypoint_error_mean_m"] == pytest.approx(ref["keypoint_error_mean_m"], abs=0.002)
