"""`rwsdk run` cases that lost or duplicated work: same-named files in two folders (one unit id, one dropped),
two runs on one output folder, staging left by an interrupted export, no display (GLFW abort), and a folder
recording (a HOT3D capture folder)."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import rwsdk
from rwsdk.errors import ValidationError

h5py = pytest.importorskip("h5py")
REPO = Path(__file__).resolve().parents[3]

TOML = """
[input]
folder = "demos"
pattern = "{pattern}"
[retarget]
embodiments = ["panda"]
retime = false
{extra}
[export]
formats = ["npz", "hdf5"]
out = "out"
"""


def _config(tmp: Path, pattern: str = "*.npz", extra: str = "") -> Path:
    p = tmp / "PIPELINE.toml"
    p.write_text(TOML.format(pattern=pattern, extra=extra))
    return p


def _demos(tmp: Path, names: dict[str, int]) -> dict[str, int]:
    """Save generated pick-and-place demos (seed per relative path); returns their frame counts."""
    frames = {}
    for rel, seed in names.items():
        path = tmp / "demos" / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        demo = rwsdk.generate_pick_and_place(seed=seed)
        rwsdk.save(demo, path)
        frames[rel] = demo.num_frames
    return frames


def _cli(args: list[str], cwd: Path, env: dict[str, str] | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "rwsdk", "run", *args], cwd=cwd, env=env or dict(os.environ), capture_output=True,
        text=True, timeout=timeout, stdin=subprocess.DEVNULL,
    )  # fmt: skip


def _run(cfg_path: Path, **kw):
    from rwsdk_export.pipeline import load_config, run_pipeline

    return run_pipeline(load_config(cfg_path), progress=False, **kw)


def test_unit_ids_are_unique_and_stable(tmp_path):
    from rwsdk_export.pipeline.work import unit_id

    top = tmp_path / "demos"
    assert unit_id(top / "a/demo.npz", "panda", top) == "a+demo__panda"
    assert unit_id(top / "b/demo.npz", "panda", top) == "b+demo__panda"
    assert unit_id(top / "pp0.npz", "panda", top) == "pp0__panda"  # a top-level file keeps the old id
    assert unit_id(top / "my take+1.npz", "ur5e", top) == "my%20take%2B1__ur5e"  # spaces and '+' escaped
    assert unit_id(top / "x/y+z.npz", "panda", top) != unit_id(top / "x+y/z.npz", "panda", top)


def test_same_named_demos_in_two_folders_are_two_units(tmp_path):
    frames = _demos(tmp_path, {"a/demo.npz": 0, "b/demo.npz": 1})  # 120 and 121 frames
    assert frames["a/demo.npz"] != frames["b/demo.npz"]
    summary = _run(_config(tmp_path, "*/demo.npz"))
    assert summary["units"] == 2 and summary["done"] == 2 and summary["episodes_kept"] == 2
    out = tmp_path / "out"
    units = {json.loads(p.read_text())["unit"]: json.loads(p.read_text()) for p in (out / "work").glob("*/unit.json")}
    assert sorted(units) == ["a+demo__panda", "b+demo__panda"]
    for rel in ("a/demo.npz", "b/demo.npz"):
        unit = units[rel.replace("/demo.npz", "+demo__panda")]
        assert unit["demo"] == str(tmp_path / "demos" / rel)
        eid = unit["episodes"][0]["episode_id"]
        with np.load(out / "export/npz" / f"{eid}.npz") as z:
            assert z["q"].shape[0] == frames[rel]  # each unit exported its own demo
    with h5py.File(out / "export/hdf5/panda.hdf5", "r") as f:
        assert sorted(f["data"][k].attrs["episode_id"] for k in f["data"]) == sorted(
            u["episodes"][0]["episode_id"] for u in units.values()
        )
    manifest = [json.loads(line) for line in (out / "manifest.jsonl").read_text().splitlines()]
    assert sorted(r["unit"] for r in manifest if r["status"] == "done") == sorted(units)


def test_inputs_that_differ_only_in_suffix_are_refused(tmp_path):
    _demos(tmp_path, {"demo.npz": 0})
    shutil.copy(tmp_path / "demos/demo.npz", tmp_path / "demos/demo.hoi")
    with pytest.raises(ValidationError, match=re.escape("demo.hoi and demo.npz -> 'demo'")):
        _run(_config(tmp_path, "demo.*"))


HOLD = """
import sys
from pathlib import Path
from rwsdk_export.pipeline.lock import RunLock
with RunLock(Path(sys.argv[1])):
    print("locked", flush=True)
    sys.stdin.read()  # hold until the test closes stdin
"""


def test_second_run_on_one_output_folder_refuses_then_waits(tmp_path):
    from rwsdk_export.pipeline.lock import RunInProgressError

    _demos(tmp_path, {"pp0.npz": 0})
    cfg = _config(tmp_path)
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(tmp_path / "out")], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(RunInProgressError, match=f"pid {holder.pid} "):
            _run(cfg)
        assert not (tmp_path / "out/work").exists()  # refused before any work
        proc = _cli([str(cfg), "--no-progress"], tmp_path)
        assert proc.returncode == 1 and f"another rwsdk run (pid {holder.pid}" in proc.stderr
        late = subprocess.Popen([sys.executable, "-m", "rwsdk", "run", str(cfg), "--no-progress", "--json", "--wait", "120"],
                                cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
        time.sleep(3.0)
        assert late.poll() is None  # waiting for the holder
    finally:
        holder.stdin.close()
        holder.wait(30)
    out, err = late.communicate(timeout=300)
    assert late.returncode == 0, err
    assert json.loads(out)["done"] == 1 and json.loads(out)["stale_lock"] is None


def test_two_concurrent_runs_never_duplicate_units(tmp_path):
    _demos(tmp_path, {"pp0.npz": 0, "pp1.npz": 1})
    cfg = _config(tmp_path)
    procs = [subprocess.Popen([sys.executable, "-m", "rwsdk", "run", str(cfg), "--no-progress", "--json"], cwd=tmp_path,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]  # fmt: skip
    results = [p.communicate(timeout=600) + (p.returncode,) for p in procs]
    done = [json.loads(line) for line in (tmp_path / "out/manifest.jsonl").read_text().splitlines()]
    assert sorted(r["unit"] for r in done if r["status"] == "done") == ["pp0__panda", "pp1__panda"]  # each once
    ok = [r for r in results if r[2] == 0]
    assert ok, results
    for stdout, stderr, rc in results:  # the other one refused, or came after the first and found nothing to do
        assert rc == 0 or "another rwsdk run" in stderr, stderr
        if rc == 0 and stdout is not ok[0][0]:
            assert json.loads(stdout)["ran_now"] == 0


def test_stale_lock_of_a_killed_run_is_taken_over(tmp_path):
    _demos(tmp_path, {"pp0.npz": 0})
    (tmp_path / "out").mkdir()
    (tmp_path / "out/run.lock").write_text(json.dumps({"pid": 999_999_999, "host": "gone", "started": "then"}))
    with pytest.warns(UserWarning, match="stale lock"):
        summary = _run(_config(tmp_path))
    assert summary["done"] == 1 and summary["stale_lock"]["pid"] == 999_999_999
    assert (tmp_path / "out/run.lock").read_text() == ""  # released


def test_staging_of_interrupted_exports_is_removed(tmp_path):
    from rwsdk_export._common import staging_dir

    _demos(tmp_path, {"pp0.npz": 0})
    cfg = _config(tmp_path)
    assert _run(cfg)["staging_cleaned"] == []
    export = tmp_path / "out/export"
    npz_tmp = staging_dir(export / "npz")  # what the npz exporter stages in: .npz.<random>
    (npz_tmp / "pp0__panda__orig.npz").write_bytes(b"half written")
    lerobot_tmp = staging_dir(export / "lerobot" / "panda")  # .panda.<random> under lerobot/
    (lerobot_tmp / "meta").mkdir()
    (export / "hdf5" / f".panda.hdf5.tmp{os.getpid()}").write_bytes(b"half")  # the HDF5 exporter's temp file
    (export / ".hdf5.hdf5.tmp123").write_bytes(b"half")  # the same from the one-file layout of earlier versions

    def visible() -> set[Path]:
        return {
            p.relative_to(export) for p in export.rglob("*") if not any(x.startswith(".") for x in p.relative_to(export).parts)
        }

    before = visible()
    summary = _run(cfg)
    assert sorted(summary["staging_cleaned"]) == sorted(
        [npz_tmp.name, f"lerobot/{lerobot_tmp.name}", f"hdf5/.panda.hdf5.tmp{os.getpid()}", ".hdf5.hdf5.tmp123"]
    )
    assert not [p for p in export.rglob(".*")]
    assert {p.relative_to(export) for p in export.rglob("*")} == before  # the finished exports are all there
    with np.load(export / "npz/pp0__panda__orig.npz") as z:
        assert z["q"].shape[0] == 120


def test_gl_candidates(monkeypatch):
    from rwsdk_export.pipeline.gl import candidates, choose_gl

    for var in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY"):
        monkeypatch.delenv(var, raising=False)
    assert candidates() == ["egl", "osmesa"]
    monkeypatch.setenv("DISPLAY", ":7")
    assert candidates() == ["glfw", "egl", "osmesa"]
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    assert candidates() == ["osmesa"] and candidates("egl") == ["egl"]
    with pytest.raises(ValidationError, match="one of"):
        choose_gl("vulkan")


RENDER = '[render]\ncameras = ["third_person"]\nwidth = 32\nheight = 24'


def test_headless_run_picks_a_backend_itself(tmp_path):
    """No DISPLAY and no MUJOCO_GL: `rwsdk run` with [render] picks EGL (this machine has it) instead of aborting
    in GLFW; --gl osmesa forces OSMesa; --gl glfw without a display is a one-line error, not rc 134."""
    _demos(tmp_path, {"pp0.npz": 0})
    cfg = _config(tmp_path, extra=RENDER)
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY", "PYOPENGL_PLATFORM")}
    proc = _cli([str(cfg), "--no-progress", "--json"], tmp_path, env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    summary = json.loads(proc.stdout)
    assert summary["gl"] == "egl" and summary["done"] == 1
    with h5py.File(tmp_path / "out/export/hdf5/panda.hdf5", "r") as f:
        frames = f["data/demo_0/obs/third_person_image"][()]
    assert frames.shape == (120, 24, 32, 3) and frames.std() > 1.0  # real pictures, not a blank buffer
    shutil.rmtree(tmp_path / "out")
    proc = _cli([str(cfg), "--no-progress", "--json", "--gl", "osmesa"], tmp_path, env)
    assert proc.returncode == 0 and json.loads(proc.stdout)["gl"] == "osmesa", proc.stderr[-2000:]
    proc = _cli([str(cfg), "--no-progress", "--gl", "glfw"], tmp_path, env)
    assert proc.returncode == 1 and "gl: expected an OpenGL backend" in proc.stderr and "glfw:" in proc.stderr


def test_folder_recording_hot3d_capture(tmp_path):
    """A HOT3D capture is a folder (tests/data/hot3d, Apache-2.0): `pattern = "P0003_*"` matches it and the
    unit reads it (before, the planner took files only: "no demo matches 'P0003_*'")."""
    shutil.copytree(REPO / "tests/data/hot3d", tmp_path / "demos")
    cfg = _config(tmp_path, "P0003_*", "[replay]\nkeep_failed = true")
    summary = _run(cfg)
    assert summary["units"] == 1 and summary["failed"] == 0, summary["failures"]
    unit = json.loads((tmp_path / "out/work/P0003_c701bd11__panda/unit.json").read_text())
    assert unit["demo"] == str(tmp_path / "demos/P0003_c701bd11") and len(unit["episodes"]) == 1
    with np.load(tmp_path / "out/export/npz/P0003_c701bd11__panda__orig.npz") as z:
        assert z["q"].shape[0] == rwsdk.load_demo(tmp_path / "demos/P0003_c701bd11").num_frames


@pytest.mark.parametrize("site", [False, True])
def test_retarget_estimator_options_reach_the_grasp_estimator(tmp_path: Path, site: bool) -> None:
    """[retarget] estimator_options go to the arms' grasp estimator: the episode's trajectory records the mesh grasp
    site only when it was asked for (robowheel_grasp's metadata["grasp_site"])."""
    _demos(tmp_path, {"pp0.npz": 0})
    extra = ("estimator_options = { grasp_site = true }" if site else "") + "\n[replay]\nkeep_failed = true"
    summary = _run(_config(tmp_path, extra=extra))
    assert summary["done"] == 1, summary
    (traj_file,) = (tmp_path / "out" / "work" / "pp0__panda").glob("*__orig.traj.npz")
    grasp = rwsdk.io.native.load_trajectory(traj_file).metadata["grasp"]
    assert ("grasp_site" in grasp) is site, sorted(grasp)


def test_the_gl_backend_is_chosen_before_the_config_imports_mujoco(tmp_path, monkeypatch):
    """rwsdk run with [render] picks the OpenGL backend before load_config: expanding a group such as "all-arms"
    imports mujoco, after which the backend is fixed (it was GLFW on a machine without a display: BrokenProcessPool)."""
    import argparse

    import rwsdk_export.pipeline as pipeline
    import rwsdk_export.pipeline.gl as gl
    from rwsdk_export.command import RunCommand, _asks_for_frames

    (tmp_path / "plain").mkdir()
    assert not _asks_for_frames(_config(tmp_path / "plain"))
    assert not _asks_for_frames(tmp_path / "missing.toml")
    cfg = _config(tmp_path, extra='[render]\ncameras = ["third_person"]')
    assert _asks_for_frames(cfg)
    order = []
    monkeypatch.setattr(gl, "choose_gl", lambda requested=None: order.append("gl") or "egl")

    def load(path):
        order.append("config")
        raise ValidationError("stop", "here", "the test")

    monkeypatch.setattr(pipeline, "load_config", load)
    parser = argparse.ArgumentParser()
    command = RunCommand()
    command.add_arguments(parser)
    with pytest.raises(ValidationError):
        command.run(parser.parse_args([str(cfg)]))
    assert order == ["gl", "config"]
