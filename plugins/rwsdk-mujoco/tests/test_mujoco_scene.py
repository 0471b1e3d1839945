"""Scene building: every arm compiles from its URDF / MJCF, MuJoCo FK equals the embodiment's, it steps cleanly."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import trimesh
from mujoco_testlib import demo, embodiment
from rwsdk_mujoco.episode import set_joint_positions, tcp_pose
from rwsdk_mujoco.objects import object_geometry, rest_height
from rwsdk_mujoco.robot_mjcf import _urdf_with_paths
from rwsdk_mujoco.scene import build_scene

from rwsdk.core import ObjectTrack
from rwsdk.errors import FileFormatError, ValidationError

ARMS = ("panda", "iiwa7", "so100", "xarm7", "ur5e", "kinova_gen3", "sawyer")


@pytest.mark.parametrize("arm", ARMS)
def test_scene_fk_matches_embodiment_and_steps_one_second(arm: str) -> None:
    emb = embodiment(arm)
    obj = demo(0).objects[0]
    geom = object_geometry(obj)
    sc = build_scene(emb.model, emb.joint_names, [(geom, obj.poses[0])], table_z=rest_height(geom, obj.poses[0]))
    assert {mujoco.mj_id2name(sc.model, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(sc.model.ncam)} >= {"third_person", "wrist"}
    assert len(sc.columns) >= emb.model.nq  # every arm joint has a servo
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = rng.uniform(emb.model.lower, emb.model.upper)
        set_joint_positions(sc, q)
        mujoco.mj_kinematics(sc.model, sc.data)
        np.testing.assert_allclose(tcp_pose(sc), emb.model.fk(q), atol=1e-9)
    home = np.concatenate([emb.spec.home, emb.spec.gripper.open])[: len(emb.joint_names)]
    mujoco.mj_resetData(sc.model, sc.data)
    set_joint_positions(sc, home + rng.normal(0.0, 1e-3, home.shape))  # deterministic noise
    mujoco.mj_forward(sc.model, sc.data)
    start = tcp_pose(sc)[:3, 3].copy()
    for _ in range(round(1.0 / sc.model.opt.timestep)):
        mujoco.mj_step(sc.model, sc.data)
    assert all(int(w.number) == 0 for w in sc.data.warning), "MuJoCo raised a simulator warning"
    assert np.linalg.norm(tcp_pose(sc)[:3, 3] - start) < 2e-3  # servos + gravity compensation hold the posture
    box = sc.data.xpos[sc.objects["box"][0]]
    assert abs(box[2] - obj.poses[0][2, 3]) < 2e-3  # the box rests on the table, not sinking or jumping


def test_urdf_mesh_that_does_not_exist_is_a_file_format_error(tmp_path) -> None:
    urdf = tmp_path / "bad.urdf"
    urdf.write_text(
        '<robot name="r"><link name="a"><visual><geometry><mesh filename="package://nope/x.stl"/></geometry></visual></link></robot>'
    )
    with pytest.raises(FileFormatError, match=r"nope/x\.stl"):
        _urdf_with_paths(urdf, (str(tmp_path),))


def test_non_convex_mesh_is_decomposed_into_convex_pieces() -> None:
    a = trimesh.creation.box((0.1, 0.02, 0.02))
    b = trimesh.creation.box((0.02, 0.1, 0.02))
    b.apply_translation((0.04, 0.04, 0.0))
    ell = trimesh.util.concatenate([a, b])  # an L shape
    assert not ell.is_convex
    t = np.arange(3) / 30.0
    geom = object_geometry(ObjectTrack("ell", t, np.tile(np.eye(4), (3, 1, 1)), mesh=ell))
    assert len(geom.pieces) >= 2
    for piece in geom.pieces:
        assert trimesh.convex.convex_hull(piece).volume <= ell.convex_hull.volume * 0.9


def test_object_without_mesh_is_rejected() -> None:
    t = np.arange(3) / 30.0
    with pytest.raises(ValidationError, match="mesh"):
        object_geometry(ObjectTrack("nomesh", t, np.tile(np.eye(4), (3, 1, 1))))
