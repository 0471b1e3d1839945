"""Native trajectory files keep RobotTrajectory.objects (schema version 2), with meshes inside the trust boundary."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest
import trimesh

import rwsdk
from rwsdk import errors
from rwsdk.conventions import make_pose
from rwsdk.io import native


def _carry(tmp_path, mesh):
    t = np.arange(6) / 30.0
    p = np.stack([0.3 + t, 0 * t, 0.8 + 0 * t], axis=1)
    poses = make_pose(np.eye(3), p)
    poses[3] = np.nan
    box = rwsdk.ObjectTrack("box", t, poses, valid=[1, 1, 1, 0, 1, 1], mesh=mesh, scale=0.5, tags=("box",), uid="b7")
    lid = rwsdk.ObjectTrack("lid", t, make_pose(np.eye(3), p + 0.1))
    return rwsdk.RobotTrajectory("g1", ("j1", "j2"), t, np.zeros((6, 2)), objects=(box, lid))


def _header(path):
    with zipfile.ZipFile(path) as z:
        return json.loads(np.load(z.open("__rwsdk__.npy")).tobytes())


def test_objects_round_trip_with_a_mesh_beside_the_file(tmp_path):
    trimesh.creation.box((0.2, 0.2, 0.2)).export(tmp_path / "box.obj")
    traj = _carry(tmp_path, tmp_path / "box.obj")
    out = rwsdk.load_trajectory(rwsdk.save(traj, tmp_path / "t.npz"))
    assert _header(tmp_path / "t.npz")["objects"][0]["mesh"] == {"path": "box.obj"}
    assert [o.name for o in out.objects] == ["box", "lid"]
    a, b = traj.objects[0], out.objects[0]
    np.testing.assert_array_equal(b.poses, a.poses)  # NaN on the invalid frame, bit for bit elsewhere
    assert b.valid.tolist() == a.valid.tolist() and (b.scale, b.tags, b.uid) == (0.5, ("box",), "b7")
    assert b.mesh == str((tmp_path / "box.obj").resolve()) and out.objects[1].mesh is None
    np.testing.assert_allclose(b.load_mesh().extents, [0.1, 0.1, 0.1])  # scale applied once


def test_a_mesh_outside_the_folder_or_in_memory_is_embedded(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "out").mkdir()
    outside = tmp_path / "meshes" / "box.obj"
    trimesh.creation.box((0.2, 0.4, 0.2)).export(outside)
    for name, mesh in (("file", outside), ("memory", trimesh.creation.box((0.2, 0.4, 0.2)))):
        path = rwsdk.save(_carry(tmp_path, mesh), tmp_path / "out" / f"{name}.npz")
        assert _header(path)["objects"][0]["mesh"]["embedded"] is True
    outside.unlink()  # the embedded copy needs no file outside the trajectory's folder
    for name in ("file", "memory"):
        box = rwsdk.load_trajectory(tmp_path / "out" / f"{name}.npz").objects[0]
        np.testing.assert_allclose(box.load_mesh().extents, [0.1, 0.2, 0.1])  # stored unscaled, scale 0.5 kept
    with pytest.raises(errors.ValidationError, match=r"objects\[box\].mesh.*readable mesh"):
        rwsdk.save(_carry(tmp_path, outside), tmp_path / "out" / "u.npz")


@pytest.mark.parametrize(
    ("rel", "why"),
    [("../secret.obj", "outside the file's folder"), ("/etc/passwd", "relative to the file's folder"),
     ("link.obj", "outside the file's folder"), ("missing.obj", "no such regular file")],
    ids=["dotdot", "absolute", "symlink-out", "missing"],
)  # fmt: skip
def test_a_mesh_path_leaving_the_file_folder_is_refused(tmp_path, rel, why):
    (tmp_path / "d").mkdir()
    trimesh.creation.box((0.2, 0.2, 0.2)).export(tmp_path / "secret.obj")
    (tmp_path / "d" / "link.obj").symlink_to(tmp_path / "secret.obj")
    trimesh.creation.box((0.2, 0.2, 0.2)).export(tmp_path / "d" / "box.obj")
    path = rwsdk.save(_carry(tmp_path, tmp_path / "d" / "box.obj"), tmp_path / "d" / "t.npz")
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    header = _header(path)
    header["objects"][0]["mesh"] = {"path": rel}
    arrays["__rwsdk__"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    np.savez(path, **arrays)
    with pytest.raises(errors.FileFormatError, match=why):
        rwsdk.load_trajectory(path)


def test_version_1_trajectory_files_still_load(tmp_path, monkeypatch):
    monkeypatch.setattr(native, "SCHEMA_VERSION", 1)
    t = np.arange(3) / 30.0
    path = rwsdk.save(rwsdk.RobotTrajectory("arm", ("j",), t, np.zeros((3, 1))), tmp_path / "v1.npz")
    header = _header(path)
    del header["objects"]  # what rwsdk wrote before objects existed
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["__rwsdk__"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    np.savez(path, **arrays)
    monkeypatch.undo()
    assert header["schema_version"] == 1 and native.SCHEMA_VERSION == 2
    assert rwsdk.load_trajectory(path).objects == ()
