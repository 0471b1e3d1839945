"""Replaying a retimed arm trajectory (more frames than the demo, ``metadata["source_time"]``) in MuJoCo: the
hold segments follow the demo's clock, and Kinova Gen3 places the box of a fast demo it fails without retiming."""

from __future__ import annotations

import argparse
import dataclasses
import functools

import numpy as np
import pytest
from mujoco_testlib import embodiment, simulator
from rwsdk_mujoco.simulator import _hold_mask, source_frames

import rwsdk
from rwsdk.cli import replay as replay_cli
from rwsdk.errors import ValidationError


@functools.cache
def _fast_demo():
    return rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=103, speed=2.0))[0]


@functools.cache
def _solves():
    emb = embodiment("kinova_gen3")
    return rwsdk.retarget(_fast_demo(), emb), rwsdk.retarget(_fast_demo(), emb, retime=True)


def test_retimed_kinova_places_the_box_it_misplaces_without_retiming() -> None:
    """Open-loop set-down (``setdown_speed=0``: the trajectory as planned) isolates the retiming: the lagging plain
    trajectory misplaces the box, the retimed one places it. The closed-loop set-down (rwsdk_mujoco.setdown, the
    default) puts the box down as it sits in the jaws and rescues the plain one too (measured 2026-12-24)."""
    plain, timed = _solves()
    assert timed.metadata["retime"]["retimed"] and timed.num_frames > plain.num_frames
    emb, demo = embodiment("kinova_gen3"), _fast_demo()
    before = simulator().replay(emb, plain, demo, setdown_speed=0.0)
    after = simulator().replay(emb, timed, demo, setdown_speed=0.0)
    assert before.mode == after.mode == "physics"
    assert not before.success
    assert after.success, after.reason
    assert after.frames == timed.num_frames and after.object_pos_error < before.object_pos_error
    closed_loop = simulator().replay(emb, plain, demo)
    assert closed_loop.success and closed_loop.object_pos_error < before.object_pos_error, closed_loop.reason


def test_hold_mask_follows_the_demo_clock_of_a_retimed_trajectory() -> None:
    _, timed = _solves()
    demo = _fast_demo()
    src = source_frames(timed, demo)
    assert src.shape == (timed.num_frames,) and (np.diff(src) >= 0).all() and src[0] == 0 and src[-1] == demo.num_frames - 1
    hold, from_segments = _hold_mask(demo, demo.objects[0].name, np.asarray(timed.gripper), src)
    assert from_segments
    segs = [s for s in demo.segments if s.label == "hold"]
    assert segs, "the generated demo has a hold segment"
    t_src = np.asarray(timed.metadata["source_time"])
    inside = np.zeros(len(t_src), bool)
    for s in segs:
        end = demo.timestamps[s.end] if s.end < demo.num_frames else np.inf
        inside |= (t_src >= demo.timestamps[s.start] - 1e-9) & (t_src < end - 1e-9)
    np.testing.assert_array_equal(hold, inside)
    assert hold.sum() > sum(min(s.end, demo.num_frames) - s.start for s in segs)  # the slowed hold has more frames


def test_mismatched_or_bad_source_time_is_a_typed_error() -> None:
    plain, timed = _solves()
    demo = _fast_demo()
    short = dataclasses.replace(timed, metadata={k: v for k, v in timed.metadata.items() if k != "source_time"})
    with pytest.raises(ValidationError, match="demo frames"):
        simulator().replay(embodiment("kinova_gen3"), short, demo)
    src = np.asarray(timed.metadata["source_time"])
    for bad in (src[:-1], src[::-1], np.where(np.arange(len(src)) == 3, np.nan, src), src + 10.0):
        broken = dataclasses.replace(timed, metadata={**timed.metadata, "source_time": bad.tolist()})
        with pytest.raises(ValidationError, match="source_time"):
            source_frames(broken, demo)
    np.testing.assert_array_equal(source_frames(plain, demo), np.arange(demo.num_frames))


def test_replay_cli_retimes_and_says_so(capsys) -> None:
    p = argparse.ArgumentParser(prog="rwsdk")
    replay_cli.register(p.add_subparsers(dest="command"))
    on = p.parse_args(["replay", "--generate", "1", "--seed0", "103", "--speed", "2", "-e", "kinova_gen3", "--json"])
    doc = replay_cli.run_table(on)
    cell = doc["table"][0]
    assert doc["retime"] and cell["retimed"] == 1 and cell["stretch_max"] > 1.05 and cell["successes"] == 1
    assert doc["episodes"][0]["retime"]["retimed"]
    replay_cli.print_table(doc)
    assert f"1/1 (physics) retimed 1, max {cell['stretch_max']:.2f}x" in capsys.readouterr().out
    off = p.parse_args(["replay", "--generate", "1", "--seed0", "103", "--speed", "2", "-e", "kinova_gen3", "--no-retime"])
    doc = replay_cli.run_table(off)
    assert doc["retime"] is False and doc["table"][0]["retimed"] == 0 and doc["episodes"][0]["retime"] is None


def test_render_of_a_retimed_trajectory_shows_the_demo_on_its_own_clock(tmp_path) -> None:
    import imageio.v2 as imageio
    from rwsdk_mujoco.render import render_replay

    _, timed = _solves()
    out, report = render_replay(simulator(), embodiment("kinova_gen3"), timed, _fast_demo(), tmp_path / "r.mp4",
                                width=32, height=32, progress=False)  # fmt: skip
    frames = imageio.mimread(str(out), memtest=False)
    assert len(frames) == timed.num_frames == report.frames
    assert frames[0].shape == (32, 3 * 32, 3)  # demo | third person | wrist
