"""BOP scene files and BOP19 results CSVs, written to the spec from known poses, read back."""

from __future__ import annotations

import numpy as np
import pytest
from adapters_testlib import bop_results_line, random_poses, write_bop_scene
from rwsdk_adapters import BopResultsReader, BopSceneReader

import rwsdk
from rwsdk.conventions import invert_pose
from rwsdk.errors import FileFormatError, ValidationError

K = np.array([[572.4, 0.0, 325.3], [0.0, 573.6, 242.0], [0.0, 0.0, 1.0]])
IDS = [0, 5, 10, 15]


@pytest.fixture
def scene(tmp_path):
    rng = np.random.default_rng(7)
    objs = {1: random_poses(rng, 4, 0.5), 5: random_poses(rng, 4, 0.5)}
    objs[5][2] = np.nan  # object 5 not annotated in the third image
    T_cw = random_poses(rng, 4, 1.0)
    write_bop_scene(tmp_path / "000048", IDS, objs, K, T_cw)
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "obj_000005.ply").write_text("ply\n")
    return tmp_path / "000048", objs, T_cw


def test_scene_poses_validity_names_and_timestamps(scene):
    folder, objs, _ = scene
    demo = rwsdk.load_demo(folder, fps=10.0, models_dir=folder.parent / "models")
    assert demo.provenance["reader"] == "bop" and demo.frame == "camera"
    np.testing.assert_allclose(demo.timestamps, np.array(IDS) / 10.0)
    assert [o.name for o in demo.objects] == ["obj_000001", "obj_000005"]
    o1, o5 = demo.objects
    np.testing.assert_allclose(o1.poses, objs[1], atol=1e-12)
    assert o5.valid.tolist() == [True, True, False, True] and np.isnan(o5.poses[2]).all()
    np.testing.assert_allclose(o5.poses[o5.valid], objs[5][[0, 1, 3]], atol=1e-12)
    assert o5.mesh.endswith("obj_000005.ply") and o5.scale == 0.001 and o1.mesh is None and o1.scale == 1.0
    np.testing.assert_allclose(demo.camera.intrinsics, K)


def test_scene_extrinsics_lift_objects_to_world(scene):
    folder, objs, T_cw = scene
    world = rwsdk.lift_to_world(BopSceneReader().read(folder))
    np.testing.assert_allclose(world.objects[0].poses, invert_pose(T_cw) @ objs[1], atol=1e-9)


def test_rounded_rotations_are_repaired_and_counted(tmp_path):
    rng = np.random.default_rng(3)
    P = random_poses(rng, 3, 0.4)
    write_bop_scene(tmp_path, [0, 1, 2], {2: P}, K, digits=5)
    demo = BopSceneReader().read(tmp_path)
    R = demo.objects[0].poses[:, :3, :3]
    np.testing.assert_allclose(R @ np.swapaxes(R, 1, 2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    np.testing.assert_allclose(R, P[:, :3, :3], atol=2e-5)
    assert "3 rotations projected onto SO(3)" in " ".join(demo.provenance["conversions"])


def test_scene_errors_name_file_and_annotation(tmp_path):
    P = random_poses(np.random.default_rng(1), 1, 0.3)
    P[0, :3, :3] *= 1.1  # a scaled matrix is not a rotation
    write_bop_scene(tmp_path, [0], {4: P}, K)
    with pytest.raises(FileFormatError, match="image 0 annotation 0: not a rotation"):
        BopSceneReader().read(tmp_path)
    (tmp_path / "scene_camera.json").unlink()
    assert not BopSceneReader().sniff(tmp_path)
    with pytest.raises(FileFormatError, match=r"scene_camera\.json: missing"):
        BopSceneReader().read(tmp_path)


def _results(tmp_path, lines):
    p = tmp_path / "megapose_ycbv-test.csv"
    p.write_text("scene_id,im_id,obj_id,score,R,t,time\n" + "\n".join(lines) + "\n")
    return p


def test_results_keep_the_best_score_per_image_and_object(tmp_path):
    rng = np.random.default_rng(11)
    good, bad, other = random_poses(rng, 3, 0.5)
    p = _results(
        tmp_path,
        [bop_results_line(48, 3, 1, 0.9, good), bop_results_line(48, 3, 1, 0.2, bad), bop_results_line(48, 7, 2, 0.5, other)],
    )
    assert rwsdk.find_reader(p) == "bop_results"
    demo = BopResultsReader().read(p, fps=30.0)
    np.testing.assert_allclose(demo.timestamps, [0.1, 7 / 30])
    o1, o2 = demo.objects
    np.testing.assert_allclose(o1.poses[0], good, atol=1e-12)
    assert o1.valid.tolist() == [True, False] and o2.valid.tolist() == [False, True]
    assert "1 others dropped" in " ".join(demo.provenance["conversions"])


def test_results_with_several_scenes_need_scene_id_and_bad_rows_name_the_line(tmp_path):
    T = random_poses(np.random.default_rng(2), 1, 0.2)[0]
    p = _results(tmp_path, [bop_results_line(1, 0, 1, 0.5, T), bop_results_line(2, 0, 1, 0.5, T)])
    with pytest.raises(ValidationError, match="scene_id"):
        BopResultsReader().read(p)
    assert BopResultsReader().read(p, scene_id=2).num_frames == 1
    fields = bop_results_line(1, 0, 1, 0.5, T).split(",")
    fields[4] = " ".join(fields[4].split()[:8])  # R with 8 numbers
    p = _results(tmp_path, [",".join(fields)])
    with pytest.raises(FileFormatError, match=r"line 2: expected 9 numbers \(R row-wise\)"):
        BopResultsReader().read(p)
