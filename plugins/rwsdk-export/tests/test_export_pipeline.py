"""`rwsdk run PIPELINE.toml`: a folder of good and malformed demos, killed mid-way with SIGKILL and resumed."""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import rwsdk
from rwsdk.errors import FileFormatError
from rwsdk.io.native import save

pq = pytest.importorskip("pyarrow.parquet")
h5py = pytest.importorskip("h5py")

TOML = """
[input]
folder = "demos"
[retarget]
embodiments = ["panda"]
[[augment]]
name = "hand_mirror"
[[augment]]
name = "trajectory"
options = {{ count = 1, seed = 0, xy_range = 0.03, yaw_range = 0.2 }}
[export]
formats = ["npz", "hdf5", "lerobot"]
out = "out"
lerobot = {{ chunks_size = 500 }}
[run]
workers = {workers}
"""


def _parser() -> argparse.ArgumentParser:
    """The ``rwsdk`` parser, with ``run`` reached through this distribution's ``rwsdk.commands`` entry point."""
    from rwsdk.cli.main import build_parser

    return build_parser()


@pytest.fixture()
def folder(tmp_path: Path) -> Path:
    d = tmp_path / "demos"
    d.mkdir()
    for seed in (0, 1, 2):
        save(rwsdk.generate_pick_and_place(seed=seed), d / f"pp{seed}.npz")
    (d / "garbage.npz").write_bytes(b"\x00 definitely not a zip archive")
    handless = rwsdk.generate_pick_and_place(seed=3)
    save(handless.replace(hands=(), segments=()), d / "nohands.npz")
    return tmp_path


def _write(folder: Path, workers: int) -> Path:
    p = folder / "PIPELINE.toml"
    p.write_text(TOML.format(workers=workers))
    return p


def _check_outputs(out: Path, n_units_done: int) -> None:
    summary = json.loads((out / "summary.json").read_text())
    assert summary["done"] == n_units_done and summary["failed"] == 2
    stages = {f["unit"]: f["stage"] for f in summary["failures"]}
    assert stages["garbage__panda"] == "read"
    assert "nohands__panda" in stages
    ids = []
    for d in sorted((out / "work").glob("*/unit.json")):
        ids += [e["episode_id"] for e in json.loads(d.read_text())["episodes"]]
    assert len(ids) == len(set(ids)) == summary["episodes_kept"]
    assert summary["episodes_kept"] >= n_units_done  # at least the original of each demo
    info = json.loads((out / "export/lerobot/panda/meta/info.json").read_text())
    assert info["total_episodes"] == len(ids) and info["chunks_size"] == 500  # [export] lerobot options
    assert sorted(json.loads((out / "export/lerobot/panda/meta/rwsdk.json").read_text())["episode_ids"]) == sorted(ids)
    data = pq.read_table(out / "export/lerobot/panda/data/chunk-000/file-000.parquet")
    assert data.num_rows == info["total_frames"]
    assert sorted(set(data.column("episode_index").to_pylist())) == list(range(len(ids)))
    with h5py.File(out / "export/hdf5/panda.hdf5", "r") as f:
        assert sorted(f["data"][k].attrs["episode_id"] for k in f["data"]) == sorted(ids)
    sides = {
        json.loads(d.read_text())["unit"]: [e["augmentation"] for e in json.loads(d.read_text())["episodes"]]
        for d in (out / "work").glob("*/unit.json")
    }
    assert all("orig" in v for v in sides.values())


def test_run_mixed_folder(folder):
    args = _parser().parse_args(["run", str(_write(folder, 2)), "--no-progress"])
    assert args.func(args) == 1  # some units failed, listed in the summary
    _check_outputs(folder / "out", 3)
    # a second run recomputes nothing and retries no failure
    args = _parser().parse_args(["run", str(folder / "PIPELINE.toml"), "--no-progress", "--json"])
    before = {p: p.stat().st_mtime_ns for p in (folder / "out/work").glob("*/unit.json")}
    args.func(args)
    after = {p: p.stat().st_mtime_ns for p in (folder / "out/work").glob("*/unit.json")}
    assert before == after
    s = json.loads((folder / "out/summary.json").read_text())
    assert s["ran_now"] == 0 and s["skipped_finished_or_failed"] == 5


def test_kill9_and_resume(folder):
    toml = _write(folder, 1)
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "rwsdk", "run", str(toml), "--no-progress"],
        cwd=folder,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    work = folder / "out" / "work"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not any(p for p in work.glob("*/unit.json") if not p.parent.name.startswith(".")):
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    first = {p: p.stat().st_mtime_ns for p in work.glob("*/unit.json") if not p.parent.name.startswith(".")}
    if not first:
        pytest.fail("the first run finished no unit within 120 s")
    if (folder / "out/summary.json").exists():
        pytest.skip("the killed run had already finished: nothing left to resume")
    args = _parser().parse_args(["run", str(toml), "--no-progress"])
    with pytest.warns(UserWarning, match="stale lock"):
        args.func(args)
    for p, t in first.items():
        assert p.stat().st_mtime_ns == t, f"{p.parent.name} was recomputed"
    assert not [p for p in work.iterdir() if p.name.startswith(".")]
    summary = json.loads((folder / "out/summary.json").read_text())
    assert summary["ran_now"] >= 1  # the resumed run did the rest
    assert summary["stale_lock"]["pid"] == proc.pid  # the killed run's lock file, detected and taken over
    _check_outputs(folder / "out", 3)


def test_config_errors(tmp_path):
    from rwsdk_export.pipeline import load_config

    p = tmp_path / "bad.toml"
    p.write_text('[input]\nfolder = "x"\n[retarget]\nembodiments = ["panda"]\n[export]\nformats = ["npz"]\nout = "o"\n[bogus]\n')
    with pytest.raises(FileFormatError, match="unknown sections"):
        load_config(p)
    p.write_text('[input]\nfolder = 3\n[retarget]\nembodiments = ["panda"]\n[export]\nout = "o"\n')
    with pytest.raises(FileFormatError, match="'folder'"):
        load_config(p)
    p.write_text('[input]\nfolder = "x"\n[retarget]\nembodiments = ["panda"]\n[export]\nout = "o"\n[run]\nworkers = 0\n')
    with pytest.raises(FileFormatError, match="workers"):
        load_config(p)
    head = '[input]\nfolder = "x"\n[retarget]\nembodiments = ["panda"]\n[export]\nout = "o"\n'
    p.write_text(head + "lerobot = { chunks_size = 1 }\n")
    with pytest.raises(FileFormatError, match=r"not in export\.formats"):
        load_config(p)
    p.write_text(head + 'formats = ["lerobot"]\nlerobot = 3\n')
    with pytest.raises(FileFormatError, match="table of exporter options"):
        load_config(p)
    p.write_text("[input\n")
    with pytest.raises(FileFormatError, match="TOML"):
        load_config(p)


def test_manifest_torn_last_line(tmp_path):
    from rwsdk_export.pipeline import manifest

    log = tmp_path / "m.jsonl"
    manifest.append(log, {"unit": "a", "status": "done"})
    with open(log, "a") as f:
        f.write('{"unit": "b", "sta')  # a kill -9 in the middle of a write
    assert manifest.read(log) == [{"unit": "a", "status": "done"}]
    log.write_text('{"unit": "a"\n{"unit": "b"}\n')
    with pytest.raises(FileFormatError, match="line 1"):
        manifest.read(log)


def test_ray_backend_local_instance(folder):
    pytest.importorskip("ray")
    args = _parser().parse_args(["run", str(_write(folder, 1)), "--no-progress", "--backend", "ray", "-j", "1"])
    assert args.func(args) == 1
    _check_outputs(folder / "out", 3)


def test_address_needs_ray(folder):
    from rwsdk.errors import ValidationError

    args = _parser().parse_args(["run", str(_write(folder, 1)), "--address", "ray://x:1"])
    with pytest.raises(ValidationError, match="--backend ray"):
        args.func(args)
