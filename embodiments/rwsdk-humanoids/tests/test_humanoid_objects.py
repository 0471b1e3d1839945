"""A humanoid trajectory carries the demo's objects (RobotTrajectory.objects), on its frames, with their meshes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh
from rwsdk_readers.smplh import SMPLH_JOINT_NAMES

import rwsdk

from humanoid_helpers import embodiment

SAMPLE = Path(__file__).parent / "data" / "smplh_from_cmu" / "131_01_smplh_joints.npz"


def carry_take(tmp_path: Path, frames: int = 40) -> rwsdk.HOIDemo:
    """The bundled SMPL-H walk with a 0.3 m box between the wrists (a synthetic two-handed carry), canonical."""
    with np.load(SAMPLE) as z:
        joints = z["joints"][:frames]
        fps = float(z["fps"])
    mid = 0.5 * (joints[:, SMPLH_JOINT_NAMES.index("left_wrist")] + joints[:, SMPLH_JOINT_NAMES.index("right_wrist")])
    poses = np.tile(np.eye(4), (frames, 1, 1))
    poses[:, :3, 3] = mid
    np.savez(tmp_path / "carry.npz", joints=joints, fps=fps, object_poses=poses, object_name=np.array("box"))
    trimesh.creation.box((0.3, 0.3, 0.3)).export(tmp_path / "box.obj")
    demo = rwsdk.load_demo(tmp_path / "carry.npz")
    box = demo.objects[0]
    demo = demo.replace(objects=(rwsdk.ObjectTrack(box.name, box.timestamps, box.poses, mesh=tmp_path / "box.obj"),))
    return rwsdk.canonicalize(demo)[0]


def test_humanoid_trajectory_carries_the_demo_objects(tmp_path: Path) -> None:
    demo = carry_take(tmp_path)
    traj = embodiment("g1").retarget(demo)
    assert [o.name for o in traj.objects] == ["box"]
    box = traj.objects[0]
    np.testing.assert_array_equal(box.timestamps, traj.timestamps)
    assert box.mesh == str(tmp_path / "box.obj") and box.valid.all()
    assert np.isfinite(box.poses).all()
    plain = embodiment("g1").retarget(demo.replace(objects=()))
    assert plain.objects == ()
