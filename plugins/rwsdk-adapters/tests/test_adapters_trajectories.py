"""FoundationPose ob_in_cam folders, COLMAP text models and TUM trajectories, written to spec."""

from __future__ import annotations

import numpy as np
import pytest
from adapters_testlib import random_poses, write_colmap_text, write_tum
from rwsdk_adapters import ColmapReader, FoundationPoseReader, TumTrajectoryReader, with_camera_trajectory
from scipy.spatial.transform import Rotation

import rwsdk
from rwsdk.conventions import invert_pose
from rwsdk.errors import FileFormatError, LengthMismatchError


def _foundationpose(tmp_path, poses, stems):
    d = tmp_path / "debug" / "ob_in_cam"
    d.mkdir(parents=True)
    for s, P in zip(stems, poses):
        np.savetxt(d / f"{s}.txt", P)  # exactly how FoundationPose's demo writes them
    return d


def test_foundationpose_poses_order_and_ns_timestamps(tmp_path):
    P = random_poses(np.random.default_rng(5), 3, 0.6)
    stems = ["1581120424100262102", "1581120424148532296", "1581120424200000000"]
    d = _foundationpose(tmp_path, P[[2, 0, 1]], [stems[2], stems[0], stems[1]])
    np.savetxt(d.parent / "cam_K.txt", np.array([[600.0, 0, 320], [0, 600.0, 240], [0, 0, 1]]))
    assert rwsdk.find_reader(d.parent) == "foundationpose"
    demo = FoundationPoseReader().read(d.parent, stem_unit="ns", name="mustard")
    np.testing.assert_allclose(demo.objects[0].poses, P, atol=1e-15)
    np.testing.assert_allclose(demo.timestamps, [0.0, 0.048270194, 0.099737898])
    assert demo.objects[0].name == "mustard" and demo.camera.intrinsics[0, 0] == 600.0
    by_index = FoundationPoseReader().read(d, fps=15.0)
    np.testing.assert_allclose(by_index.timestamps, [0.0, 1 / 15, 2 / 15])


def test_foundationpose_rejects_a_bad_last_row(tmp_path):
    P = random_poses(np.random.default_rng(6), 1, 0.2)
    P[0, 3, 0] = 0.5
    d = _foundationpose(tmp_path, P, ["0"])
    with pytest.raises(FileFormatError, match=r"0\.txt: last row must be 0 0 0 1"):
        FoundationPoseReader().read(d)


def test_colmap_model_gives_camera_to_world_sorted_by_name(tmp_path):
    T_cw = random_poses(np.random.default_rng(8), 3, 2.0)
    names = ["frame_002.png", "frame_000.png", "frame_001.png"]
    write_colmap_text(tmp_path / "sparse" / "0", names, T_cw, "SIMPLE_RADIAL 640 480 525.0 319.5 239.5 0.01", {"frame_000.png"})
    assert rwsdk.find_reader(tmp_path) == "colmap"
    demo = ColmapReader().read(tmp_path, fps=10.0)
    assert demo.provenance["image_names"] == sorted(names)
    T_wc = demo.camera.T_world_camera
    np.testing.assert_allclose(T_wc, invert_pose(T_cw[[1, 2, 0]]), atol=1e-12)
    np.testing.assert_allclose(demo.camera.intrinsics, [[525.0, 0, 319.5], [0, 525.0, 239.5], [0, 0, 1]])
    assert (demo.camera.width, demo.camera.height) == (640, 480)
    assert any("distortion" in c for c in demo.provenance["conversions"])


def test_colmap_bad_quaternion_names_the_line(tmp_path):
    T_cw = random_poses(np.random.default_rng(9), 1, 1.0)
    write_colmap_text(tmp_path, ["a.png"], T_cw, "PINHOLE 64 48 50 51 32 24")
    text = (tmp_path / "images.txt").read_text().split("\n")
    parts = text[2].split()
    parts[1] = "2.0"
    text[2] = " ".join(parts)
    (tmp_path / "images.txt").write_text("\n".join(text))
    with pytest.raises(FileFormatError, match=r"images\.txt: line 3: quaternion"):
        ColmapReader().read(tmp_path)


def test_tum_trajectory_converts_xyzw_and_shifts_time(tmp_path):
    T_wc = random_poses(np.random.default_rng(10), 4, 1.5)
    stamps = [1305031102.175304, 1305031102.211214, 1305031102.243211, 1305031102.275326]
    p = tmp_path / "droid_traj.txt"
    write_tum(p, stamps, T_wc)
    assert rwsdk.find_reader(p) == "tum_trajectory"
    demo = TumTrajectoryReader().read(p)
    np.testing.assert_allclose(demo.camera.T_world_camera, T_wc, atol=1e-12)
    np.testing.assert_allclose(demo.timestamps, np.array(stamps) - stamps[0], atol=1e-9)
    q_xyzw = Rotation.from_matrix(T_wc[0, :3, :3]).as_quat()
    assert demo.provenance["quaternion_order_read"].startswith("xyzw")
    np.testing.assert_allclose(Rotation.from_quat(q_xyzw).as_matrix(), demo.camera.T_world_camera[0, :3, :3], atol=1e-12)


def test_tum_rejects_time_going_back(tmp_path):
    p = tmp_path / "traj.txt"
    write_tum(p, [0.0, 0.2, 0.1], random_poses(np.random.default_rng(12), 3))
    with pytest.raises(FileFormatError, match=r"line 3 and line 4 are backwards \(0\.2 then 0\.1 s\)"):
        TumTrajectoryReader().read(p)


def test_camera_trajectory_lifts_a_camera_frame_object_track(tmp_path):
    rng = np.random.default_rng(13)
    P_co, T_wc = random_poses(rng, 3, 0.5), random_poses(rng, 3, 1.0)
    d = _foundationpose(tmp_path, P_co, ["0", "1", "2"])
    p = tmp_path / "traj.txt"
    write_tum(p, [0.0, 1 / 30, 2 / 30], T_wc)
    objects, traj = FoundationPoseReader().read(d), TumTrajectoryReader().read(p)
    world = rwsdk.lift_to_world(with_camera_trajectory(objects, traj, match_timestamps=True))
    np.testing.assert_allclose(world.objects[0].poses, T_wc @ P_co, atol=1e-9)
    write_tum(p, [0.0, 0.1], T_wc[:2])
    with pytest.raises(LengthMismatchError):
        with_camera_trajectory(objects, TumTrajectoryReader().read(p))
