"""`rwsdk inspect` / `plugins` over the first-party readers and the real data copied into tests/data."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from test_cli import assert_one_line_error, run

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
MEDIAPIPE = ROOT / "rwsdk" / "samples" / "mediapipe_right_hand" / "right_hand_keypoints.npy"


def inspect_json(path: Path, *extra: str) -> dict:
    return json.loads(run("inspect", str(path), "--json", *extra, check=True).stdout)


def test_the_four_readers_are_listed_as_loaded():
    doc = json.loads(run("plugins", "--kind", "reader", "--json", check=True).stdout)
    status = {p["name"]: (p["status"], p["distribution"]) for p in doc["plugins"]}
    for name in ("mediapipe", "hot3d", "bvh", "aria_mps"):
        assert status[name] == ("loaded", "rwsdk-readers"), status


@pytest.mark.parametrize(
    ("path", "frames", "hands", "objects", "body"),
    [
        (MEDIAPIPE, 621, {"right": 621}, 0, None),
        (DATA / "hot3d" / "P0003_c701bd11", 34, {"left": 34, "right": 34}, 6, None),  # one frame per capture instant
        (DATA / "bvh_cmu" / "131_01.bvh", 994, {}, 0, 31),
        (DATA / "aria_mps" / "hand_tracking_results_v1.csv", 8, {"left": 3, "right": 3}, 0, None),
        (DATA / "aria_mps" / "wrist_and_palm_poses_v2.csv", 122, {"left": 0, "right": 6}, 0, None),
    ],
    ids=["mediapipe", "hot3d", "bvh", "aria-landmarks", "aria-wrist-palm"],
)
def test_inspect_reports_frames_hands_objects_body(path, frames, hands, objects, body):
    info = inspect_json(path)
    assert info["frames"] == frames
    assert {h["side"]: h["valid_frames"] for h in info["hands"]} == hands
    assert len(info["objects"]) == objects
    assert (info["body"] or {}).get("joints") == body


def test_hot3d_objects_have_names_and_meshes():
    info = inspect_json(DATA / "hot3d" / "P0003_c701bd11")
    names = {o["name"] for o in info["objects"]}
    assert {"mug_white", "keyboard", "cellphone", "mouse"} <= names
    with_mesh = [o["name"] for o in info["objects"] if o["mesh"]]
    assert len(with_mesh) >= 3  # the test copy omits the 3.8 MB puzzle_toy mesh


def test_canonicalize_hot3d_from_the_cli(tmp_path):
    out = tmp_path / "hot3d_canon.npz"
    doc = json.loads(run("canonicalize", str(DATA / "hot3d" / "P0003_c701bd11"), "--out", str(out), "--json", check=True).stdout)
    assert doc["frames"] == 34 and doc["canonical_frame"]["object"] is not None
    assert inspect_json(out)["frame"] == "canonical"


def test_malformed_inputs_give_one_line_errors(tmp_path):
    # truncated CSV: cut in the middle of a row
    csv = (DATA / "aria_mps" / "hand_tracking_results_v1.csv").read_text()
    bad = tmp_path / "hand_tracking_results.csv"
    bad.write_text(csv[: len(csv) // 2])
    assert_one_line_error(run("inspect", str(bad), "--reader", "aria_mps"), str(bad.name))
    # NaN inside a valid MediaPipe frame (only one coordinate: not a "missing frame")
    kp = np.load(MEDIAPIPE)[:10].copy()
    kp[4, 8, 1] = np.nan
    npy = tmp_path / "hand.npy"
    np.save(npy, kp)
    assert_one_line_error(run("inspect", str(npy), "--reader", "mediapipe"), "hand.npy")
    # wrong shape
    np.save(npy, np.zeros((10, 20, 3)))
    assert_one_line_error(run("inspect", str(npy), "--reader", "mediapipe"))
    # truncated BVH
    bvh = tmp_path / "walk.bvh"
    bvh.write_text((DATA / "bvh_cmu" / "131_01.bvh").read_text()[:5000])
    assert_one_line_error(run("inspect", str(bvh), "--reader", "bvh"), "walk.bvh")
    # unknown reader
    assert_one_line_error(run("inspect", str(npy), "--reader", "nope"), "no reader plugin named 'nope'")
