"""``rwsdk replay`` and ``rwsdk render`` through their own register() (the lead wires them into the CLI)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest
from mujoco_testlib import demo, render_in_subprocess, trajectory

import rwsdk
from rwsdk.cli import render as render_cli
from rwsdk.cli import replay as replay_cli
from rwsdk.errors import ValidationError


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rwsdk")
    sub = p.add_subparsers(dest="command")
    replay_cli.register(sub)
    render_cli.register(sub)
    return p


def test_replay_table_json_counts_match_the_episodes(tmp_path, capsys) -> None:
    out = tmp_path / "table.json"
    args = _parser().parse_args(["replay", "--generate", "2", "-e", "panda", "-e", "ur5e", "--out", str(out)])
    assert args.func(args) == 0
    doc = json.loads(out.read_text())
    cells = {c["embodiment"]: c for c in doc["table"]}
    assert set(cells) == {"panda", "ur5e"}
    for name, cell in cells.items():
        eps = [e for e in doc["episodes"] if e["embodiment"] == name]
        assert cell["trials"] == len(eps) == 2
        assert cell["successes"] == sum(e["success"] for e in eps)
    assert cells["panda"]["modes"] == ["physics"] and cells["ur5e"]["modes"] == ["physics"]  # ur5e: composed Robotiq
    assert cells["ur5e"]["successes"] == 2
    printed = capsys.readouterr().out
    assert "pick_and_place" in printed and f"{cells['panda']['successes']}/2 (physics)" in printed


def test_replay_without_demos_is_a_typed_error() -> None:
    args = _parser().parse_args(["replay", "-e", "panda"])
    with pytest.raises(ValidationError, match="nothing to replay"):
        args.func(args)


def test_render_writes_an_mp4_with_robot_and_object(tmp_path) -> None:
    iio = pytest.importorskip("imageio.v2", reason="imageio (rwsdk-mujoco[render]) is not installed")
    pytest.importorskip("imageio_ffmpeg", reason="imageio-ffmpeg (rwsdk-mujoco[render]) is not installed")
    traj_path, demo_path = tmp_path / "traj.npz", tmp_path / "demo.npz"
    rwsdk.save(trajectory("panda"), traj_path)
    rwsdk.save(demo(0), demo_path)
    out = tmp_path / "video.mp4"
    argv = [str(traj_path), "--demo", str(demo_path), "--out", str(out), "--gl", "egl",
            "--width", "160", "--height", "112", "--no-progress"]  # fmt: skip
    proc = render_in_subprocess(argv)
    assert "success=True" in proc.stdout
    frames = list(iio.get_reader(str(out)).iter_data())
    assert len(frames) >= trajectory("panda").num_frames - 1
    assert frames[0].shape == (112, 3 * 160, 3)  # demo | third-person | wrist
    third = np.stack([f[:, 160:320].astype(float) for f in frames])
    assert third.std(axis=0).mean() > 1.0  # the robot moves in the third-person view
    reddish = (third[..., 0] > 1.5 * third[..., 2] + 30) & (third[..., 0] > 100)
    assert reddish[:15].any(axis=(1, 2)).all()  # the red box is in view before the gripper reaches it
    demo_panel = np.stack([f[:, :160].astype(float) for f in frames[:15]])
    blue = (demo_panel[..., 2] > demo_panel[..., 0] + 40) & (demo_panel[..., 2] > 120)
    assert blue.any(axis=(1, 2)).all()  # the blue hand keypoints are drawn in the demo panel


def test_render_rejects_a_non_mp4_output(tmp_path) -> None:
    args = _parser().parse_args(["render", str(tmp_path / "t.npz"), "--out", str(tmp_path / "v.avi")])
    with pytest.raises(ValidationError, match="mp4"):
        args.func(args)


def test_replay_generates_pinch_demos_of_another_size_and_refines_the_grasp(tmp_path) -> None:
    out = tmp_path / "pinch.json"
    base = ["replay", "--generate", "1", "--seed0", "601", "--grasp", "finger_only", "-e", "panda"]
    args = _parser().parse_args([*base, "--object-size", "0.05", "0.05", "0.08", "--refine-grasp", "--out", str(out)])
    assert args.func(args) == 0
    (ep,) = json.loads(out.read_text())["episodes"]
    assert "grasp=finger_only" in ep["episode"] and "size=(0.05, 0.05, 0.08)" in ep["episode"]
    assert ep["success"], ep["reason"]  # the raw pinch of this demo fails (test_grasp_align), the refined one holds
    with pytest.raises(SystemExit):
        _parser().parse_args([*base, "--grasp", "fist"])
    bad = _parser().parse_args([*base, "--object-size", "0.5", "0.05", "0.08"])
    with pytest.raises(ValidationError, match="object_size"):
        bad.func(bad)


TACO = Path(__file__).parents[2] / "rwsdk-readers" / "tests" / "data" / "hoi_taco" / "taco_20231104_010.npz"


@pytest.mark.skipif(not TACO.exists(), reason="the bundled TACO take (rwsdk-readers test data) is not in this checkout")
@pytest.mark.filterwarnings("ignore::UserWarning")  # the take's mirrored-hand note, gripper_pose's palm-normal flip
def test_replay_grasp_site_lifts_the_taco_roller(tmp_path) -> None:
    out = tmp_path / "taco.json"
    base = ["replay", str(TACO), "-e", "ur5e", "--mode", "physics", "--hold-rot-tol", "0.3", "--out", str(out)]
    args = _parser().parse_args([*base, "--grasp-site"])
    assert args.func(args) == 0
    (ep,) = json.loads(out.read_text())["episodes"]
    (hold,) = ep["holds"]
    assert ep["success"], ep["reason"]
    assert hold["sim_lift"] >= 0.5 * hold["human_lift"] > 0.07  # carried, as the human carried it
