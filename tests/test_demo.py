"""``rwsdk demo``: the real chain on the bundled TACO take, read back with h5py, pyarrow and the MP4 container.

The suite runs the demo on one embodiment (``-e allegro-right``: a hand retargets in well under a second, so the
unit's time is its three physically replayed and rendered episodes); the default (seven arms, two hands) is the
same pipeline with more units and is measured by hand (docs/data_engine.md, "rwsdk demo").
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import rwsdk
from rwsdk.demo import NEEDED, TASK, missing_plugins, pipeline_toml, run_demo, sample_path
from rwsdk.plugins.registry import Registry

TAKE = "taco_20231104_010"


def test_the_take_is_package_data_with_its_licence() -> None:
    folder = sample_path().parent
    assert sample_path().is_file() and (folder / "roller.obj").is_file()
    assert "CC BY 4.0" in (folder / "PROVENANCE.md").read_text() and "Attribution" in (folder / "LICENSE").read_text()
    # the readers' tests still find it where they always did
    legacy = Path(__file__).resolve().parents[1] / "plugins/rwsdk-readers/tests/data/hoi_taco" / f"{TAKE}.npz"
    assert legacy.resolve() == sample_path().resolve()


def test_the_pipeline_toml_is_what_rwsdk_run_reads(tmp_path: Path) -> None:
    pytest.importorskip("rwsdk_export")
    from rwsdk_export.pipeline import load_config

    (tmp_path / "PIPELINE.toml").write_text(pipeline_toml(tmp_path, ["panda", "allegro-right"]))
    cfg = load_config(tmp_path / "PIPELINE.toml")
    assert cfg.folder == sample_path().parent and cfg.pattern == f"{TAKE}.npz" and cfg.reader == "hoi_npz"
    assert cfg.embodiments == ("panda", "allegro-right") and cfg.out == tmp_path.resolve()
    assert cfg.task == TASK and cfg.to_dict()["task"] == TASK  # the take has no instruction: the demo names it
    assert [a for a, _ in cfg.augment] == ["hand_mirror", "trajectory", "object_swap"]
    assert cfg.render is not None and set(cfg.formats) == {"lerobot", "hdf5"} and cfg.keep_failed
    assert cfg.estimator_options == {"grasp_site": True}  # the arms grasp the roller from its mesh
    assert cfg.to_dict()["estimator_options"] == {"grasp_site": True}  # what the workers get


def test_demo_runs_the_real_chain_and_its_outputs_read_back(tmp_path: Path) -> None:
    h5py = pytest.importorskip("h5py")
    pq = pytest.importorskip("pyarrow.parquet")
    if missing_plugins():
        pytest.skip(f"the full chain needs {missing_plugins()}")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "rwsdk", "demo", "--out", str(out), "-e", "allegro-right", "-j", "1", "--no-progress"]
    proc = subprocess.run([*cmd, "--json"], capture_output=True, text=True, timeout=1200, check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    doc = json.loads(proc.stdout)
    assert doc["recording"]["path"] == str(sample_path()) and "TACO" in doc["recording"]["description"]
    assert doc["frames"] == 135
    (row,) = doc["embodiments"]
    assert row["embodiment"] == "allegro-right" and 0 < row["frames_in_tolerance"] <= row["frames"] == 135
    assert isinstance(row["replay_success"], bool) and row["episodes_exported"] >= 1
    assert row["augmented"] >= 1 and 0 <= row["augmented_kept"] <= row["augmented"]
    assert row["augment_skipped"] == 1  # hand_mirror is for arms (it swaps the hand's side)
    # LeRobot v3: one dataset, its episodes name the recording, one MP4 per camera file
    ds = out / "export" / "lerobot" / "allegro-right"
    info = json.loads((ds / "meta" / "info.json").read_text())
    assert info["codebase_version"] == "v3.0" and info["total_episodes"] == row["episodes_exported"]
    assert info["total_frames"] >= 135 * row["episodes_exported"]
    eps = pq.read_table(sorted((ds / "meta" / "episodes").glob("*/*.parquet"))[0]).to_pydict()
    assert all(e.startswith(f"{TAKE}__allegro-right__") for e in eps["rwsdk/episode_id"])
    assert {t for ts in eps["tasks"] for t in ts} == {TASK}  # the sentence, not an empty task
    tasks = pq.read_table(ds / "meta" / "tasks.parquet")  # LeRobot reads the sentence from the pandas index
    assert json.loads(tasks.schema.metadata[b"pandas"])["index_columns"] == ["task"]
    assert tasks.to_pydict() == {"task_index": [0], "task": [TASK]}
    success = dict(zip(eps["rwsdk/episode_id"], eps["rwsdk/success"]))
    assert success.pop(f"{TAKE}__allegro-right__orig") == row["replay_success"]  # kept, flagged, either way
    assert list(success.values()) == [True] * row["augmented_kept"]  # an augmented episode only when it replayed
    (mp4,) = doc["exports"]["mp4"]
    head = Path(mp4).read_bytes()[:12]
    assert head[4:8] == b"ftyp", head  # an ISO media file
    # HDF5: one file for the embodiment, one demo group per exported episode, named after the recording
    with h5py.File(out / "export" / "hdf5" / "allegro-right.hdf5", "r") as f:
        groups = list(f["data"])
        assert len(groups) == row["episodes_exported"]
        assert all(str(f["data"][g].attrs["episode_id"]).startswith(f"{TAKE}__") for g in groups)
    # the original episode, the canonical take, the plot, the report
    traj = rwsdk.load(out / "allegro-right" / "trajectory.npz")
    assert traj.embodiment == "allegro-right" and traj.num_frames == 135
    assert rwsdk.load(out / "demo.npz").frame == "canonical"
    assert json.loads((out / "report.json").read_text())["recording"]["path"] == str(sample_path())
    # a second run resumes: nothing is recomputed, the same table comes back
    again = subprocess.run([*cmd, "--json"], capture_output=True, text=True, timeout=600, check=False)
    assert again.returncode == 0, again.stderr[-2000:]
    assert json.loads(again.stdout)["pipeline"]["ran_now"] == 0
    assert json.loads(again.stdout)["embodiments"] == doc["embodiments"]


def test_without_the_plugins_the_demo_retargets_and_says_what_it_skipped(tmp_path, capsys, monkeypatch) -> None:
    """A plain ``pip install rwsdk``: no reader for the take, no pipeline; the synthetic sample is retargeted."""
    empty = Registry(paths=[str(tmp_path / "nothing-installed")])
    missing = missing_plugins(empty)
    assert len(missing) == len(NEEDED) and any("rwsdk-export" in m for m in missing)
    monkeypatch.setattr("rwsdk.demo.missing_plugins", lambda registry=None: missing)
    monkeypatch.setattr("rwsdk.demo.default_registry", lambda: empty)
    assert run_demo(tmp_path / "out", embodiments=("so100",)) == 0
    captured = capsys.readouterr()
    assert "skipped physical replay, augmentation and the LeRobot / HDF5 / MP4 export" in captured.err
    assert "command run (rwsdk-export)" in captured.err and "synthetic pick-and-place" in captured.out
    assert (tmp_path / "out" / "so100" / "trajectory.npz").is_file()
