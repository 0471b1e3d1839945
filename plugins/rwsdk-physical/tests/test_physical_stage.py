"""The penetration resolver as a pipeline stage (issue 16 item 6): rwsdk.canonical_actions(resolve_penetration=True)."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import rwsdk
from rwsdk.actions import PENETRATION_RESOLVER, penetration_stage

TACO = Path(__file__).parents[2] / "rwsdk-readers" / "tests" / "data" / "hoi_taco" / "taco_20231104_010.npz"


@pytest.fixture(scope="module")
def taco() -> tuple[rwsdk.HOIDemo, rwsdk.HOIDemo]:
    if not TACO.exists():
        pytest.skip("the bundled TACO take (rwsdk-readers test data) is not in this checkout")
    canon = rwsdk.canonicalize(rwsdk.load_demo(TACO))[0]
    return canon, penetration_stage(canon)


def test_stage_moves_the_hand_out_of_the_roller_and_records_it(taco):
    canon, resolved = taco
    rec = resolved.provenance[PENETRATION_RESOLVER]
    assert rec["ran"] and rec["name"] == PENETRATION_RESOLVER and rec["distribution"] == "rwsdk-physical"
    # measured 2026-12-24 on the take: 14.2 mm deepest before, 13.6 mm after; 105 frames moved
    assert rec["depth_before_max_m"] > 0.01
    assert rec["depth_after_max_m"] < rec["depth_before_max_m"]
    assert rec["frames_changed"] > 50
    moved = np.abs(resolved.hands[0].keypoints - canon.hands[0].keypoints).max(axis=(1, 2))
    assert (moved > 0).sum() == rec["frames_changed"]
    assert np.array_equal(resolved.objects[0].poses, canon.objects[0].poses)  # objects stay where they were
    assert penetration_stage(resolved) is resolved  # a demo that went through the stage is not resolved twice


def test_canonical_actions_carry_the_stage_into_provenance(taco):
    canon, resolved = taco
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # robowheel_grasp's palm-normal flip note on this take
        acts = rwsdk.canonical_actions(resolved, hands=("right",))
        plain = rwsdk.canonical_actions(canon, hands=("right",))
    assert acts.provenance[PENETRATION_RESOLVER] == resolved.provenance[PENETRATION_RESOLVER]
    assert PENETRATION_RESOLVER not in plain.provenance
    assert not np.allclose(acts.grasps["right"].ee_poses[40], plain.grasps["right"].ee_poses[40])


def test_stage_without_an_object_mesh_records_that_it_did_not_run():
    canon = rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=0))[0]
    bare = canon.replace(objects=tuple(o.__class__(**{**o.__dict__, "mesh": None}) for o in canon.objects))
    acts = rwsdk.canonical_actions(bare, hands=(), resolve_penetration=True)
    assert acts.provenance[PENETRATION_RESOLVER] == {"ran": False, "reason": "no object with a mesh"}
    assert np.array_equal(acts.demo.hands[0].keypoints, bare.hands[0].keypoints)


def test_cli_retarget_resolve_penetration_records_the_stage_in_the_trajectory(taco, tmp_path):
    from rwsdk.cli.main import main
    from rwsdk.io.native import load_trajectory

    _, resolved = taco
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["retarget", str(TACO), "-e", "ur5e", "--resolve-penetration", "--out", str(tmp_path / "out")]) == 0
    meta = load_trajectory(tmp_path / "out" / "ur5e" / "trajectory.npz").metadata["canonical_actions"]
    rec = meta[PENETRATION_RESOLVER]
    assert rec["ran"] and rec["depth_after_max_m"] < rec["depth_before_max_m"]
    assert rec["depth_before_max_m"] == pytest.approx(resolved.provenance[PENETRATION_RESOLVER]["depth_before_max_m"])


def test_pipeline_option_runs_the_stage_before_retargeting(tmp_path):
    """``[retarget] resolve_penetration = true`` in ``rwsdk run``: parsed, and every kept episode's trajectory records it."""
    pytest.importorskip("rwsdk_export")
    from rwsdk_export.pipeline import load_config
    from rwsdk_export.pipeline.work import run_unit

    from rwsdk.errors import FileFormatError
    from rwsdk.io.native import load_trajectory

    demos = tmp_path / "demos"
    demos.mkdir()
    rwsdk.save(rwsdk.generate_pick_and_place(seed=0), demos / "pp0.npz")
    toml = tmp_path / "PIPELINE.toml"
    body = (
        '[input]\nfolder = "demos"\n[retarget]\nembodiments = ["panda"]\nresolve_penetration = {}\n'
        '[replay]\nkeep_failed = true\n[export]\nout = "out"\n'
    )
    toml.write_text(body.format('"yes"'))
    with pytest.raises(FileFormatError, match="resolve_penetration"):
        load_config(toml)
    toml.write_text(body.format("true"))
    cfg = load_config(toml)
    assert cfg.resolve_penetration and cfg.to_dict()["resolve_penetration"] is True
    rec = run_unit(cfg.to_dict(), str(demos / "pp0.npz"), "panda", str(tmp_path / "work"))
    assert rec["status"] == "done", rec
    trajs = sorted((tmp_path / "work").glob("*/*.traj.npz"))
    assert trajs
    for path in trajs:
        stage = load_trajectory(path).metadata["canonical_actions"][PENETRATION_RESOLVER]
        assert stage["ran"] and stage["depth_after_max_m"] <= stage["depth_before_max_m"] + 1e-9
