"""What `rwsdk run` no longer does twice (the `rwsdk demo` time, issue 24): a demo's read, canonical frame and
augmentations are made once per process for all its embodiments (and in the pool's parent before it forks), a failed
augmented episode is never rendered, and a kept one is rendered by a second replay that is the one-pass replay exactly;
a failed unit leaves no staging folder; every unit records its stage times."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from rwsdk_export.pipeline import load_config, prepare, run_pipeline
from rwsdk_export.pipeline.work import _replay

import rwsdk

TOML = """
[input]
folder = "demos"
[retarget]
embodiments = {embodiments}
retime = false
[[augment]]
name = "trajectory"
options = {{ count = 2, seed = 0, xy_range = 0.03, yaw_range = 0.2 }}
[replay]
keep_failed = true
{render}
[export]
formats = ["npz"]
out = "out"
"""


def _setup(tmp: Path, embodiments: list[str], render: bool = False, seeds: tuple[int, ...] = (0,)) -> Path:
    (tmp / "demos").mkdir(exist_ok=True)
    for seed in seeds:
        rwsdk.save(rwsdk.generate_pick_and_place(seed=seed), tmp / "demos" / f"pp{seed}.npz")
    cams = '[render]\ncameras = ["third_person"]\nwidth = 32\nheight = 24' if render else ""
    p = tmp / "PIPELINE.toml"
    p.write_text(TOML.format(embodiments=json.dumps(embodiments), render=cams))
    return p


def test_a_demo_is_read_canonicalized_and_augmented_once_for_all_its_embodiments(tmp_path: Path) -> None:
    cfg = load_config(_setup(tmp_path, ["panda", "ur5e"]))
    prepare._read.cache_clear()
    prepare._augmented.cache_clear()
    summary = run_pipeline(cfg, workers=1, progress=False)
    assert summary["done"] == 2, summary["failures"]
    # one read and one trajectory augmentation for two units (before: one each per unit)
    assert prepare._read.cache_info().misses == 1 and prepare._read.cache_info().hits >= 1
    assert prepare._augmented.cache_info().misses == 1 and prepare._augmented.cache_info().hits == 1
    units = {p.parent.name: json.loads(p.read_text()) for p in (cfg.out / "work").glob("*/unit.json")}
    for u in units.values():  # each unit's stage times, wall and CPU
        assert {"read", "canonicalize", "augment", "retarget", "replay"} <= set(u["timing"]), u["timing"]
        assert all(t["wall_s"] >= 0 and t["cpu_s"] >= 0 for t in u["timing"].values())
    assert units["pp0__panda"]["timing"]["retarget"]["cpu_s"] > 0
    # both embodiments got the same candidates (one draw)
    demos = [rwsdk.io.native.load_demo(f) for f in sorted((cfg.out / "work").glob("*/*__trajectory0.demo.npz"))]
    if len(demos) == 2:  # both kept their first trajectory draw
        np.testing.assert_array_equal(demos[0].hands[0].keypoints, demos[1].hands[0].keypoints)
    assert summary["timing"]["units_wall_s"] > 0


def test_a_changed_input_is_read_again(tmp_path: Path) -> None:
    path = tmp_path / "d.npz"
    cfg = {"reader": None, "augment": []}
    rwsdk.save(rwsdk.generate_pick_and_place(seed=0), path)
    first = prepare.canonical_demo(cfg, path)
    assert prepare.canonical_demo(cfg, path) is first  # cached
    rwsdk.save(rwsdk.generate_pick_and_place(seed=5), path)
    again = prepare.canonical_demo(cfg, path)
    assert again is not first
    assert again.num_frames != first.num_frames or not np.array_equal(again.hands[0].keypoints, first.hands[0].keypoints)


def test_prewarm_fills_the_caches_a_forked_worker_inherits(tmp_path: Path) -> None:
    objects = pytest.importorskip("rwsdk_mujoco.objects")
    cfg = load_config(_setup(tmp_path, ["panda", "ur5e"], seeds=(0, 1)))
    prepare._read.cache_clear()
    objects._geometry.cache_clear()
    units = [(cfg.folder / "pp0.npz", "panda"), (cfg.folder / "pp0.npz", "ur5e"), (cfg.folder / "pp1.npz", "panda")]
    warmed = prepare.prewarm(cfg.to_dict(), units, 2)
    assert warmed == [str(cfg.folder / "pp0.npz")]  # the inputs of the first two units only
    assert prepare._read.cache_info().currsize == 1
    assert objects._geometry.cache_info().currsize >= 1  # the box's convex pieces, made once here
    # a bad input is left for its unit to record
    (cfg.folder / "bad.npz").write_bytes(b"not a zip")
    assert prepare.prewarm(cfg.to_dict(), [(cfg.folder / "bad.npz", "panda")], 1) == []


def test_pool_run_with_prewarm_matches_an_inline_run(tmp_path: Path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    ca, cb = load_config(_setup(a, ["panda", "allegro-right"])), load_config(_setup(b, ["panda", "allegro-right"]))
    prepare._read.cache_clear()
    prepare._augmented.cache_clear()
    sa = run_pipeline(ca, workers=1, progress=False)
    prepare._read.cache_clear()
    prepare._augmented.cache_clear()
    sb = run_pipeline(cb, workers=2, progress=False)
    assert sb["timing"]["prewarmed"] == [str(cb.folder / "pp0.npz")]
    assert sa["episodes_kept"] == sb["episodes_kept"] and sa["done"] == sb["done"] == 2
    for f in sorted((ca.out / "export" / "npz").glob("*.npz")):
        with np.load(f) as x, np.load(cb.out / "export" / "npz" / f.name) as y:
            np.testing.assert_array_equal(x["q"], y["q"])


def test_a_failed_unit_leaves_no_staging_folder(tmp_path: Path) -> None:
    cfg = load_config(_setup(tmp_path, ["panda"]))
    demo = rwsdk.load_demo(cfg.folder / "pp0.npz")
    rwsdk.save(demo.replace(hands=(), segments=()), cfg.folder / "pp0.npz")  # fails at retarget, after staging began
    with pytest.warns(UserWarning, match="nothing exported"):
        summary = run_pipeline(cfg, workers=1, progress=False)
    assert summary["failed"] == 1 and summary["failures"][0]["unit"] == "pp0__panda"
    assert not list((cfg.out / "work").glob(".*"))


def test_a_kept_episode_rendered_after_its_replay_is_the_one_pass_replay(tmp_path: Path) -> None:
    """The pipeline replays an augmented episode without the camera and renders it by a second replay only when it
    succeeds: that replay's report, simulated state and frames are those of one replay with the camera."""
    cfg = load_config(_setup(tmp_path, ["panda"], render=True)).to_dict()
    sim = rwsdk.get_plugin("simulator", "mujoco")
    emb = rwsdk.get_embodiment("panda")
    demo = rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=0))[0]
    traj = rwsdk.retarget(demo, emb)
    plain, none, rec0, _ = _replay(cfg, sim, emb, traj, demo, "e", render=False)
    first, frames1, rec1, _ = _replay(cfg, sim, emb, traj, demo, "e", render=True)
    second, frames2, rec2, _ = _replay(cfg, sim, emb, traj, demo, "e", render=True)
    assert none == {} and plain["success"]
    assert plain == first == second  # the camera changes nothing the replay judges
    assert frames1["third_person"].shape == (traj.num_frames, 24, 32, 3)
    np.testing.assert_array_equal(frames1["third_person"], frames2["third_person"])
    for k in ("q", "qd"):
        np.testing.assert_array_equal(rec0.arrays()[k], rec1.arrays()[k])
        np.testing.assert_array_equal(rec1.arrays()[k], rec2.arrays()[k])


def test_a_failed_augmented_episode_is_not_rendered(tmp_path: Path) -> None:
    """A demo whose augmented draws fail in replay: no frames file for them (before, every candidate was rendered)."""
    cfg_path = _setup(tmp_path, ["panda"], render=True)
    text = cfg_path.read_text().replace("xy_range = 0.03", "xy_range = 0.6")  # moved far out of the arm's reach
    cfg_path.write_text(text)
    cfg = load_config(cfg_path)
    summary = run_pipeline(cfg, workers=1, progress=False)
    unit = json.loads((cfg.out / "work" / "pp0__panda" / "unit.json").read_text())
    kept = {e["augmentation"] for e in unit["episodes"]}
    frames = {f.name.split("__")[-1].split(".")[0] for f in (cfg.out / "work" / "pp0__panda").glob("*.frames.npz")}
    assert frames == kept and "orig" in kept, (summary, unit["counts"])
    assert "render" not in unit["timing"] or len(kept) > 1
    if unit["counts"]["replay_failed"] == 0:
        pytest.skip(f"no augmented draw failed its replay here: {unit['counts']}")
