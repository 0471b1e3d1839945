"""The smplh_joints reader attaches the object's mesh: ``object_mesh`` or ``<object_name>.obj`` beside the file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

import rwsdk
from rwsdk.errors import FileFormatError


def _take(folder: Path, **extra) -> Path:
    rng = np.random.default_rng(0)
    joints = rng.normal(size=(5, 52, 3)) * 0.1 + [0.0, 0.0, 1.0]
    poses = np.tile(np.eye(4), (5, 1, 1))
    path = folder / "take.npz"
    np.savez(path, joints=joints, fps=30.0, object_poses=poses, object_name=np.array("box"), **extra)
    return path


def test_mesh_beside_the_take_is_attached(tmp_path: Path) -> None:
    path = _take(tmp_path)
    assert rwsdk.load_demo(path, reader="smplh_joints").objects[0].mesh is None  # none there: none attached
    trimesh.creation.box((0.2, 0.2, 0.2)).export(tmp_path / "box.obj")
    box = rwsdk.load_demo(path, reader="smplh_joints").objects[0]
    assert box.mesh == str((tmp_path / "box.obj").resolve())
    np.testing.assert_allclose(box.load_mesh().extents, [0.2, 0.2, 0.2])


def test_object_mesh_key_must_stay_inside_the_folder(tmp_path: Path) -> None:
    (tmp_path / "in").mkdir()
    trimesh.creation.box((0.2, 0.2, 0.2)).export(tmp_path / "outside.obj")
    path = _take(tmp_path / "in", object_mesh=np.array("../outside.obj"))
    with pytest.raises(FileFormatError, match="outside the file's folder"):
        rwsdk.load_demo(path, reader="smplh_joints")
    missing = _take(tmp_path / "in", object_mesh=np.array("nothing.obj"))
    with pytest.raises(FileFormatError, match="no such file"):
        rwsdk.load_demo(missing, reader="smplh_joints")
