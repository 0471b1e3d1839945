"""Scenes with several objects: the target is judged, bystanders are simulated and reported, mesh-less ones listed."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
from mujoco_testlib import demo, embodiment, simulator, trajectory
from rwsdk_mujoco.simulator import target_object

import rwsdk
from rwsdk.core import ObjectTrack
from rwsdk.errors import ValidationError

HOT3D = Path(__file__).resolve().parents[3] / "tests" / "data" / "hot3d" / "P0003_c701bd11"


def _still(name: str, d, pose: np.ndarray, mesh) -> ObjectTrack:
    n = d.num_frames
    return ObjectTrack(name, d.timestamps, np.repeat(pose[None], n, axis=0), np.ones(n, bool), mesh=mesh)


def _cluttered(seed: int = 0):
    """demo(seed) plus a box resting beside the pick-and-place path (away from the panda's base), a box floating
    0.3 m above the table and an object without a mesh."""
    d = demo(seed)
    box = d.objects[0]
    p0, p1 = box.poses[0, :3, 3], box.poses[-1, :3, 3]
    along = (p1 - p0) / np.linalg.norm(p1 - p0)
    side = np.array([-along[1], along[0], 0.0])
    base = embodiment("panda").model.base_pose[:3, 3]
    if np.dot(side, p0 - base) < 0:
        side = -side
    size = (0.04, 0.04, 0.06)
    rest = box.poses[0].copy()
    rest[:3, 3] = p0 + 0.15 * side
    rest[2, 3] = p0[2] - 0.04 + 0.03  # same table top as the demo's 8 cm box (its origin at its centre)
    high = box.poses[0].copy()
    high[:3, 3] = p0 + 0.3 * side + np.array([0.0, 0.0, 0.3])
    extra = [
        _still("bystander", d, rest, trimesh.creation.box(size)),
        _still("shelf_item", d, high, trimesh.creation.box(size)),
        _still("no_mesh", d, rest, None),
    ]
    return d.replace(objects=(*d.objects, *extra))


def test_target_is_judged_and_bystanders_are_simulated_and_reported() -> None:
    d = _cluttered()
    rep = simulator().replay(embodiment("panda"), trajectory("panda"), d)
    assert rep.mode == "physics" and rep.success, rep.reason
    assert rep.object == "box"  # the demo's hold segment names it
    assert rep.other_objects["bystander"]["body"] == "free"
    assert rep.other_objects["bystander"]["displacement"] < 0.005  # rests on the table, untouched
    assert rep.other_objects["shelf_item"] == {"body": "fixed", "displacement": 0.0}  # not on the table: fixed
    assert rep.omitted_objects == ("no_mesh",)
    assert rep.to_dict()["omitted_objects"] == ["no_mesh"]


def test_target_choice_explicit_or_the_object_that_moves_most() -> None:
    d = _cluttered()
    assert target_object(d).name == "box"
    unsegmented = d.replace(segments=())
    assert target_object(unsegmented).name == "box"  # it is the one that travels
    assert target_object(d, "bystander").name == "bystander"
    with pytest.raises(ValidationError, match="nothing_like_it"):
        simulator().replay(embodiment("panda"), trajectory("panda"), d, object="nothing_like_it")


def test_a_bystander_in_the_path_is_pushed_and_the_report_says_how_far() -> None:
    d = demo(0)
    box = d.objects[0]
    k = next(s for s in d.segments if s.label == "hold").end  # the box is put down here
    blocker = box.poses[0].copy()
    blocker[:3, 3] = box.poses[k, :3, 3]  # where the box is put down
    travel = box.poses[k, :2, 3] - box.poses[0, :2, 3]
    travel = box.poses[k, :2, 3] - box.poses[0, :2, 3]
    blocker[:2, 3] += 0.03 * travel / np.linalg.norm(travel)
    blocker[2, 3] = box.poses[0, 2, 3] - 0.04 + 0.03
    cluttered = d.replace(objects=(*d.objects, _still("blocker", d, blocker, trimesh.creation.box((0.04, 0.04, 0.06)))))
    rep = simulator().replay(embodiment("panda"), trajectory("panda"), cluttered)
    assert rep.other_objects["blocker"]["body"] == "free"
    assert rep.other_objects["blocker"]["displacement"] > 0.01  # the box is put down onto it


def test_a_flat_object_mesh_is_a_typed_error() -> None:
    d = demo(0)
    flat = trimesh.Trimesh([[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0], [0, 0.1, 0]], [[0, 1, 2], [0, 2, 3]], process=False)
    sheet = _still("sheet", d, d.objects[0].poses[0], flat)
    with pytest.raises(ValidationError, match="flat mesh"):
        simulator().replay(embodiment("panda"), trajectory("panda"), d.replace(objects=(*d.objects, sheet)))


@pytest.mark.skipif(not HOT3D.is_dir(), reason="bundled HOT3D excerpt missing")
def test_real_hot3d_scene_with_six_objects_replays() -> None:
    """A real HOT3D capture: six tracked objects, meshes for three of those the scene keeps (keyboard, mouse,
    cellphone; the excerpt ships no mesh for the others), hands that do not grasp."""
    d = rwsdk.canonicalize(rwsdk.load_demo(HOT3D))[0]
    emb = embodiment("ur5e")
    traj = rwsdk.retarget(d, emb)
    rep = simulator().replay(emb, traj, d)
    assert rep.mode == "physics"
    assert len(rep.other_objects) + len(rep.omitted_objects) == len(d.objects) - 1
    assert set(rep.omitted_objects) == {o.name for o in d.objects if o.mesh is None}
    assert rep.grasp_frames == ()  # nothing is held in this excerpt ...
    assert rep.success, rep.reason  # ... and nothing is knocked off its place
    assert rep.object_pos_error < 0.03


@pytest.mark.skipif(not HOT3D.is_dir(), reason="bundled HOT3D excerpt missing")
def test_real_hot3d_scene_renders_with_its_mesh_less_objects_as_markers(tmp_path) -> None:
    import imageio.v3 as iio
    from rwsdk_mujoco.render import render_replay

    d = rwsdk.canonicalize(rwsdk.load_demo(HOT3D))[0]
    emb = embodiment("ur5e")
    out, rep = render_replay(
        simulator(), emb, rwsdk.retarget(d, emb), d, tmp_path / "hot3d.mp4", width=64, height=48, progress=False
    )
    frames = iio.imread(out)
    assert frames.shape == (d.num_frames, 48, 3 * 64, 3) and rep.success
    assert frames[:, :, :64].std() > 5.0  # the demo panel draws the table, objects and hands
