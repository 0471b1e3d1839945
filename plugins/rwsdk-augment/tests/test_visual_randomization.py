"""Visual randomization: seeded scene edits on a real MuJoCo replay, rendered offscreen, through CLI and pipeline."""

from __future__ import annotations

import argparse
import json
import os
from typing import Any, NamedTuple

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

import rwsdk
from rwsdk.errors import FileFormatError, ValidationError
from rwsdk.io.native import save

SHORT = {"fps": 10, "speed": 2.0}  # 20 frames: the tests that render every frame (software GL) stay fast


class Replayed(NamedTuple):
    """One replay: the shared simulator plugin, what was replayed, and the scene it ran in (``sim.last_scene`` moves
    on with the next replay of any test)."""

    sim: Any
    emb: Any
    traj: Any
    demo: Any
    scene: Any


def _replayed(arm="panda", must_succeed=True, **kw) -> Replayed:
    """A replay of pick-and-place seed 0 on ``arm``."""
    if os.environ.get("MUJOCO_GL") not in ("egl", "osmesa"):
        gl = os.environ.get("MUJOCO_GL")
        pytest.skip(f"offscreen rendering needs MUJOCO_GL=egl/osmesa before mujoco is imported; it is {gl!r}")
    demo = rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=0, **kw))[0]
    emb = rwsdk.get_embodiment(arm)
    traj = rwsdk.retarget(demo, emb)
    sim = rwsdk.get_plugin("simulator", "mujoco")
    assert sim.replay(emb, traj, demo).success or not must_succeed
    return Replayed(sim, emb, traj, demo, sim.last_scene)


@pytest.fixture(scope="module")
def replayed():
    """The full-rate demo (120 frames at 30 Hz), for checks on every simulated frame."""
    return _replayed()


@pytest.fixture(scope="module")
def short():
    """The 20-frame demo, for renders of every frame."""
    return _replayed(**SHORT)


def _render(model, data, camera="third_person", size=(96, 128)):
    import mujoco

    with mujoco.Renderer(model, *size) as r:
        r.update_scene(data, camera=camera)
        return r.render().astype(float)


def _hist(img):
    return np.concatenate([np.histogram(img[..., c], bins=16, range=(0, 256))[0] for c in range(3)]) / img[..., 0].size


def test_same_seed_same_xml_and_pixels_other_seed_differs(replayed):
    from rwsdk_mujoco.randomize import RandomizedView

    traj, demo, sc = replayed.traj, replayed.demo, replayed.scene
    a, b, c = (RandomizedView(sc, s, traj, demo) for s in (5, 5, 6))
    assert a.xml() == b.xml() and a.edits == b.edits
    assert a.xml() != c.xml()
    ia, ib, ic = (_render(v.model, v.data) for v in (a, b, c))
    np.testing.assert_array_equal(ia, ib)
    assert np.abs(ia - ic).mean() > 10.0
    assert json.loads(json.dumps(a.edits)) == a.edits  # the record is plain JSON


def test_copy_without_edits_renders_the_scene_pixels():
    """sawyer: 54 materials and a flat visual mesh (zero volume); the copy must draw what the scene draws."""
    import mujoco
    from rwsdk_mujoco.visual_copy import visual_copy

    sc = _replayed(arm="sawyer", must_succeed=False, **SHORT).scene  # any outcome: only the picture counts
    vc = visual_copy(sc.model)
    m = sc.model
    for i in range(m.nlight):
        vc.spec.worldbody.add_light(
            pos=m.light_pos[i].tolist(), dir=m.light_dir[i].tolist(), type=mujoco.mjtLightType(int(m.light_type[i])),
            diffuse=m.light_diffuse[i].tolist(), castshadow=bool(m.light_castshadow[i]),
        )  # fmt: skip
    vc.compile()
    vc.sync(sc.data)
    hide_sites = mujoco.MjvOption()
    hide_sites.sitegroup[:] = 0  # as the render paths do
    for cam in ("third_person", "wrist"):
        with mujoco.Renderer(m, 96, 128) as r:
            r.update_scene(sc.data, camera=cam, scene_option=hide_sites)
            want = r.render().astype(int)
        got = _render(vc.model, vc.data, camera=cam)
        assert (np.abs(want - got).max(axis=2) > 10).mean() < 0.005, cam
    assert want.std() > 5.0  # a real picture, not an empty frame


def test_randomized_frame_differs_in_colour_statistics(replayed):
    from rwsdk_mujoco.randomize import RandomizedView

    traj, demo, sc = replayed.traj, replayed.demo, replayed.scene
    plain = _render(sc.model, sc.data)
    for seed in (0, 1, 2):
        v = RandomizedView(sc, seed, traj, demo)
        img = _render(v.model, v.data)
        tv = 0.5 * np.abs(_hist(img) - _hist(plain)).sum() / 3  # total variation of the per-channel histograms
        assert tv > 0.3, (seed, tv)


def test_distractors_clear_of_the_robot_objects_table_edge_and_each_other(replayed):
    import mujoco
    from rwsdk_mujoco.randomize import RandomizedView

    sim, emb, traj, demo, _ = replayed
    state, closest = {}, []

    def on_frame(k):
        if "v" not in state:
            state["v"] = RandomizedView(sim.last_scene, 0, traj, demo)
        v = state["v"]
        v.sync(sim.last_scene.data)
        table = mujoco.mj_name2id(v.model, mujoco.mjtObj.mjOBJ_GEOM, "vc_table_top")
        others = [g for g in range(v.model.ngeom) if g not in v.distractor_geoms and g != table]
        closest.append(min(mujoco.mj_geomDistance(v.model, v.data, a, b, 1.0, None) for a in v.distractor_geoms for b in others))

    rep = sim.replay(emb, traj, demo, on_frame=on_frame)  # the simulated robot and object, not the planned ones
    assert rep.success and len(closest) == traj.num_frames
    v = state["v"]
    m, d = v.model, v.data
    assert len(v.distractor_geoms) == 4 and min(closest) > 0.03  # margin 3 cm from the simulated robot and object
    table = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "vc_table_top")
    for i, a in enumerate(v.distractor_geoms):
        assert abs(mujoco.mj_geomDistance(m, d, a, table, 1.0, None)) < 1e-6  # resting on the table top
        rec = v.edits["distractors"][i]
        inside = np.abs(np.asarray(rec["pos"][:2]) - d.geom_xpos[table][:2]) + rec["footprint"]
        assert (inside <= m.geom_size[table][:2] - 0.03 + 1e-9).all()  # clear of the table edge
        for b in v.distractor_geoms[i + 1 :]:
            assert mujoco.mj_geomDistance(m, d, a, b, 1.0, None) > 0.03


def test_physics_replay_unchanged_and_frames_randomized(short):
    from rwsdk_export.render import replay_with_frames

    sim, emb, traj, demo, _ = short
    plain_rep, plain = replay_with_frames(sim, emb, traj, demo, cameras=("third_person",), width=64, height=48)
    rand_rep, rand = replay_with_frames(sim, emb, traj, demo, cameras=("third_person",), width=64, height=48, randomize=3)
    assert plain_rep.to_dict() == rand_rep.to_dict()
    assert plain["third_person"].shape == rand["third_person"].shape == (traj.num_frames, 48, 64, 3)
    assert np.abs(plain["third_person"].astype(float) - rand["third_person"]).mean() > 10.0


def test_bad_options_are_typed_errors(replayed):
    from rwsdk_mujoco.randomize import VisualRandomization

    for bad in ({"distractors": -1}, {"seed": -2}, {"size_range": (0.05, 0.01)}, {"margin": "x"}, {"nope": 1}):
        with pytest.raises(ValidationError):
            VisualRandomization.of(bad)
    with pytest.raises(ValidationError):
        VisualRandomization.of(True)
    sim, emb, traj, demo, _ = replayed
    with pytest.raises(ValidationError, match="lights"):
        sim.render(emb, traj, demo, "/nonexistent/never.mp4", randomize={"lights": -1})


def test_crowded_table_warns_and_places_fewer(replayed):
    from rwsdk_mujoco.randomize import RandomizedView

    traj, demo, sc = replayed.traj, replayed.demo, replayed.scene
    with pytest.warns(UserWarning, match="of 60 distractors"):
        v = RandomizedView(sc, {"seed": 0, "distractors": 60, "size_range": (0.04, 0.05), "spread": 0.3}, traj, demo)
    assert 0 < len(v.distractor_geoms) < 60


def test_visual_augmenter_from_the_registry(replayed):
    from rwsdk_augment.visual import render_randomization

    demo = replayed.demo
    aug = rwsdk.get_plugin("augmenter", "visual")
    out = aug.augment(demo, count=3, seed=1, distractors=2)
    seeds = [render_randomization(d)["seed"] for d in out]
    assert len(set(seeds)) == 3 and all(render_randomization(d)["distractors"] == 2 for d in out)
    assert all(np.array_equal(d.hands[0].keypoints, demo.hands[0].keypoints) for d in out)
    assert seeds == [render_randomization(d)["seed"] for d in aug.augment(demo, count=3, seed=1, distractors=2)]
    assert render_randomization(demo) is None
    with pytest.raises(ValidationError):
        aug.augment(demo, count=1, lights=-3)
    with pytest.raises(ValidationError):
        aug.augment(demo, count=0)
    with pytest.raises(ValidationError, match="canonical"):
        aug.augment(rwsdk.generate_pick_and_place(seed=0), count=1)


def test_cli_render_randomize(short, tmp_path):
    import imageio.v2 as iio

    from rwsdk.cli import render as render_cli

    traj, demo = short.traj, short.demo
    p = argparse.ArgumentParser(prog="rwsdk")
    render_cli.register(p.add_subparsers(dest="command"))
    save(traj, tmp_path / "t.npz")
    save(demo, tmp_path / "d.npz")
    frames = {}
    for tag, extra in (("plain", []), ("rand", ["--randomize", "4"])):
        argv = ["render", str(tmp_path / "t.npz"), "--demo", str(tmp_path / "d.npz"), "--out", str(tmp_path / f"{tag}.mp4"),
                "--gl", os.environ["MUJOCO_GL"], "--width", "64", "--height", "48", "--no-progress", *extra]  # fmt: skip
        args = p.parse_args(argv)
        assert args.func(args) == 0
        frames[tag] = np.stack(list(iio.get_reader(str(tmp_path / f"{tag}.mp4")).iter_data())).astype(float)
    assert frames["plain"].shape == frames["rand"].shape
    demo_panel = np.abs(frames["plain"][:, :, :64] - frames["rand"][:, :, :64]).mean()
    third = np.abs(frames["plain"][:, :, 64:128] - frames["rand"][:, :, 64:128]).mean()
    assert third > 10.0 and demo_panel < 2.0  # the robot panels are randomized, the human demo panel is not
    with pytest.raises(ValidationError, match="randomize"):
        bad = p.parse_args(["render", str(tmp_path / "t.npz"), "--out", str(tmp_path / "x.mp4"), "--randomize", "-1"])
        bad.func(bad)


PIPELINE = """
[input]
folder = "demos"
[retarget]
embodiments = ["panda"]
[[augment]]
name = "visual"
options = {{ count = 1, seed = 2 }}
[render]
cameras = ["third_person"]
width = 64
height = 48
{randomize}
[export]
formats = ["lerobot"]
out = "out"
"""


def test_pipeline_randomize_key_and_visual_augmenter(short, tmp_path):
    from rwsdk_export.pipeline import load_config, run_pipeline
    from rwsdk_export.render import episode_randomization, replay_with_frames

    sim, emb = short.sim, short.emb
    (tmp_path / "demos").mkdir()
    save(rwsdk.generate_pick_and_place(seed=0, **SHORT), tmp_path / "demos" / "pp0.npz")
    (tmp_path / "p.toml").write_text(PIPELINE.format(randomize="randomize = 11"))
    summary = run_pipeline(load_config(tmp_path / "p.toml"), progress=False)
    assert summary["done"] == 1 and summary["episodes_kept"] == 2
    unit = json.loads((tmp_path / "out/work/pp0__panda/unit.json").read_text())
    eps = {e["augmentation"]: e for e in unit["episodes"]}
    assert eps["orig"]["render_randomization"] == episode_randomization(11, "pp0__panda__orig")
    assert eps["visual0"]["render_randomization"]["seed"] != eps["orig"]["render_randomization"]["seed"]
    assert eps["orig"]["report"] == eps["visual0"]["report"]  # same physics, different views
    with np.load(tmp_path / "out/work/pp0__panda/pp0__panda__orig.frames.npz") as z:
        orig = z["third_person"]
    with np.load(tmp_path / "out/work/pp0__panda/pp0__panda__visual0.frames.npz") as z:
        assert np.abs(orig.astype(float) - z["third_person"]).mean() > 10.0
    demo = rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=0, **SHORT))[0]
    traj = rwsdk.retarget(demo, emb, retime=True)
    _, again = replay_with_frames(sim, emb, traj, demo, cameras=("third_person",), width=64, height=48,
                                  randomize=eps["orig"]["render_randomization"])  # fmt: skip
    np.testing.assert_array_equal(again["third_person"], orig)  # reproducible from the recorded seed
    info = json.loads((tmp_path / "out/export/lerobot/panda/meta/info.json").read_text())
    assert info["total_episodes"] == 2 and "observation.images.third_person" in info["features"]
    assert list((tmp_path / "out/export/lerobot/panda/videos/observation.images.third_person").rglob("*.mp4"))
    for text in ("randomize = true", "randomize = { distractors = -1 }"):
        (tmp_path / "bad.toml").write_text(PIPELINE.format(randomize=text))
        with pytest.raises(FileFormatError, match="randomize"):
            load_config(tmp_path / "bad.toml")
    no_render = PIPELINE.format(randomize="").replace('[render]\ncameras = ["third_person"]\nwidth = 64\nheight = 48\n', "")
    assert "[render]" not in no_render
    (tmp_path / "bad.toml").write_text(no_render)
    with pytest.raises(FileFormatError, match="visual"):
        load_config(tmp_path / "bad.toml")
