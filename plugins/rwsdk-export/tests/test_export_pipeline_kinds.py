"""`rwsdk run` with a hand, a humanoid and an arm + hand composite: each is retargeted, replayed kinematically in
MuJoCo and exported; an augmenter meant for arms only (hand_mirror) is skipped for them with its reason."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from kind_demos import kind_demo

import rwsdk

pq = pytest.importorskip("pyarrow.parquet")
h5py = pytest.importorskip("h5py")
pytest.importorskip("mujoco")

TOML = """
[input]
folder = "demos"
[retarget]
embodiments = ["allegro-right", "g1", "ur5e-inspire-right"]
[[augment]]
name = "hand_mirror"
[export]
formats = ["npz", "hdf5", "lerobot"]
out = "out"
"""


def test_run_takes_hands_humanoids_and_composites(tmp_path: Path) -> None:
    from rwsdk_export.pipeline.config import load_config
    from rwsdk_export.pipeline.runner import run_pipeline

    demos = tmp_path / "demos"
    demos.mkdir()
    rwsdk.save(kind_demo("body"), demos / "body.npz")  # CMU BVH: a body, no hands
    rwsdk.save(kind_demo("hand"), demos / "hand.npz")  # MediaPipe: a right hand
    (tmp_path / "PIPELINE.toml").write_text(TOML)
    summary = run_pipeline(load_config(tmp_path / "PIPELINE.toml"), progress=False)
    units = {json.loads(p.read_text())["unit"]: json.loads(p.read_text()) for p in (tmp_path / "out/work").glob("*/unit.json")}
    for uid in ("body__g1", "hand__allegro-right", "hand__ur5e-inspire-right"):
        assert uid in units, summary["failures"]
        unit = units[uid]
        assert unit["counts"]["kept"] == 1 and unit["counts"]["skipped"] == 1  # the original; hand_mirror skipped
        assert "hand_mirror: skipped" in unit["counts"]["reasons"]
        (ep,) = unit["episodes"]
        assert ep["success"] and ep["report"]["mode"] == "kinematic"  # replayed where MuJoCo's FK agrees
    failures = {f["unit"]: f for f in summary["failures"]}
    # a hand or composite has nothing to follow in a body-only demo: a typed, recorded failure, not an AttributeError
    assert failures["body__allegro-right"]["stage"] == "retarget"
    assert failures["body__allegro-right"]["error"].startswith("ValidationError")
    assert summary["augment_skipped"] >= 3
    out = tmp_path / "out/export"
    index = json.loads((out / "npz/index.json").read_text())
    kept = {e["embodiment"] for e in index["episodes"]}
    assert {"g1", "allegro-right", "ur5e-inspire-right"} <= kept
    assert sorted(p.name for p in (out / "hdf5").iterdir()) == sorted(f"{e}.hdf5" for e in kept)  # one per embodiment
    with h5py.File(out / "hdf5/g1.hdf5", "r") as f:
        env = json.loads(f["data"].attrs["env_args"])
        assert env["embodiments"]["g1"]["joint_units"][-7:] == ["m"] * 3 + ["1"] * 4 and env["env_name"] == "rwsdk/g1"
    for emb in ("g1", "allegro-right", "ur5e-inspire-right"):
        info = json.loads((out / "lerobot" / emb / "meta/info.json").read_text())
        assert info["total_episodes"] >= 1 and info["fps"] == pytest.approx(30.0, rel=1e-3)
