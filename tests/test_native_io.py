"""Native file format: lossless round trips, atomic writes, schema versions and corrupt files."""

from __future__ import annotations

import json
import os
import zipfile

import numpy as np
import pytest
from core_fixtures import make_demo

import rwsdk
from rwsdk import errors
from rwsdk.io import native


def _demo_with_everything(rng):
    import trimesh

    demo = make_demo(rng)
    t = demo.timestamps
    box = trimesh.creation.box((0.05, 0.06, 0.07))
    o2 = rwsdk.ObjectTrack("cube", t, demo.objects[0].poses, mesh=box, tags=("cube",), uid="42")
    o3 = rwsdk.ObjectTrack("mug", t, demo.objects[0].poses, mesh="meshes/mug.glb", scale=0.9)
    body = rwsdk.BodyTrack(("a", "b"), t, rng.normal(size=(len(t), 2, 3)), parents=(-1, 0), skeleton="smplh")
    cam = rwsdk.Camera(np.diag([600.0, 600.0, 1.0]), np.eye(4), 1280, 720)
    seg = (rwsdk.Segment("hold", 3, 9, "right", "box"),)
    return demo.replace(
        objects=(*demo.objects, o2, o3),
        body=body,
        camera=cam,
        segments=seg,
        task="pick",
        provenance={"source": "x", "conversions": ["none"]},
    )


def test_demo_round_trip_is_lossless(tmp_path, rng):
    demo = _demo_with_everything(rng)
    canon, _ = rwsdk.canonicalize(demo)
    path = rwsdk.save(canon, tmp_path / "d.npz")
    back = rwsdk.load(path)
    assert isinstance(back, rwsdk.HOIDemo)
    assert back.frame == "canonical" and np.array_equal(back.T_canonical_world, canon.T_canonical_world)
    assert np.array_equal(back.hands[0].keypoints, canon.hands[0].keypoints)  # bit for bit
    assert np.array_equal(back.hands[0].wrist_pose, canon.hands[0].wrist_pose)
    assert [o.name for o in back.objects] == ["box", "cube", "mug"]
    assert back.objects[2].mesh == "meshes/mug.glb" and back.objects[2].scale == 0.9
    assert np.array_equal(back.objects[1].mesh.vertices, demo.objects[1].mesh.vertices)
    assert back.body.parents == (-1, 0) and back.body.skeleton == "smplh"
    assert back.camera.width == 1280 and np.array_equal(back.camera.intrinsics, demo.camera.intrinsics)
    assert back.segments == canon.segments and back.task == "pick"
    assert back.provenance["canonical_frame"]["method"] == "approach"
    # and the decanonicalized copy equals the original world demo
    np.testing.assert_allclose(rwsdk.decanonicalize(back).hands[0].keypoints, demo.hands[0].keypoints, atol=1e-12)


def test_trajectory_round_trip(tmp_path, rng):
    t = np.arange(5) / 30.0
    tr = rwsdk.RobotTrajectory(
        "panda",
        ("j1", "j2", "j3"),
        t,
        rng.normal(size=(5, 3)),
        ee_poses=np.tile(np.eye(4), (5, 1, 1)),
        gripper=np.linspace(0, 1, 5),
        converged=[True, True, False, True, True],
        metadata={"backend": "builtin"},
    )
    back = rwsdk.load_trajectory(rwsdk.save(tr, tmp_path / "t.npz"))
    assert back.joint_names == tr.joint_names and np.array_equal(back.q, tr.q)
    assert back.converged.tolist() == [True, True, False, True, True]
    assert back.metadata == {"backend": "builtin"}
    with pytest.raises(errors.FileFormatError, match="not a demo"):
        rwsdk.io.native.load_demo(tmp_path / "t.npz")


def test_newer_schema_version_fails_clearly(tmp_path, rng, monkeypatch):
    monkeypatch.setattr(native, "SCHEMA_VERSION", native.SCHEMA_VERSION + 1)
    path = rwsdk.save(make_demo(rng), tmp_path / "future.npz")
    monkeypatch.undo()
    with pytest.raises(errors.SchemaVersionError) as ei:
        rwsdk.load(path)
    assert ei.value.found == native.SCHEMA_VERSION + 1 and "upgrade rwsdk" in str(ei.value)


@pytest.mark.parametrize("kind", ["truncated", "not-zip", "no-header", "bad-json", "missing"])
def test_corrupt_files_give_file_format_errors(tmp_path, rng, kind):
    path = rwsdk.save(make_demo(rng), tmp_path / "d.npz")
    if kind == "truncated":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    elif kind == "not-zip":
        path.write_text("hello")
    elif kind == "no-header":
        np.savez(path, x=np.zeros(3))
    elif kind == "bad-json":
        np.savez(path, __rwsdk__=np.frombuffer(b"{not json", dtype=np.uint8))
    else:
        path = tmp_path / "nope.npz"
    with pytest.raises(errors.FileFormatError):
        rwsdk.load(path)


def test_header_records_units_and_quaternion_order(tmp_path, rng):
    path = rwsdk.save(make_demo(rng), tmp_path / "d.npz")
    with zipfile.ZipFile(path) as z:
        header = json.loads(np.load(z.open("__rwsdk__.npy")).tobytes())
    assert header["units"] == {"length": "m", "angle": "rad", "time": "s"}
    assert header["quaternion_order"] == "wxyz" and header["schema_version"] == native.SCHEMA_VERSION


def test_write_is_atomic(tmp_path, rng, monkeypatch):
    demo = make_demo(rng)
    path = rwsdk.save(demo, tmp_path / "d.npz")
    before = path.read_bytes()

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(native.np, "savez_compressed", boom)
    with pytest.raises(OSError, match="disk full"):
        rwsdk.save(demo.replace(task="changed"), path)
    assert path.read_bytes() == before  # the old file is intact
    assert [p.name for p in tmp_path.iterdir()] == ["d.npz"]  # no temp file left behind
    assert os.access(path, os.R_OK)


def test_unserialisable_provenance_is_a_validation_error(tmp_path, rng):
    demo = make_demo(rng).replace(provenance={"x": object()})
    with pytest.raises(errors.ValidationError, match="provenance"):
        rwsdk.save(demo, tmp_path / "d.npz")
