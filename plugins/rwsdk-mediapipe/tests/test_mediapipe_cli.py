"""`rwsdk estimate VIDEO --out demo.npz`, then `rwsdk retarget`: from a hand video to robot joints."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
from mediapipe_testlib import CLIP

import rwsdk


def rwsdk_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rwsdk", *args], capture_output=True, text=True, timeout=300)


def test_estimate_then_retarget(mp_env, tmp_path):
    out = tmp_path / "video_demo.npz"
    proc = rwsdk_cli("estimate", str(CLIP), "--out", str(out), "--json")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["estimator"] == "mediapipe_hands" and doc["frames"] == 81
    assert {h["side"]: h["valid_frames"] for h in doc["hands"]} == {"right": 75}  # 6 black frames stay invalid
    demo = rwsdk.load(out)
    assert np.isnan(demo.hand("right").keypoints[~demo.hand("right").valid]).all()
    proc = rwsdk_cli("retarget", str(out), "-e", "ur5e", "--out", str(tmp_path / "rt"), "--json")
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    assert report["frames"] == 81 and report["limit_violations"] == 0


def test_estimate_errors_are_one_line(tmp_path):
    bad = tmp_path / "notavideo.mp4"
    bad.write_bytes(b"\x00" * 64)
    proc = rwsdk_cli("estimate", str(bad), "--out", str(tmp_path / "o.npz"))
    assert proc.returncode == 1 and len(proc.stderr.strip().splitlines()) == 1 and "notavideo.mp4" in proc.stderr
    assert not (tmp_path / "o.npz").exists()
    proc = rwsdk_cli("estimate", str(CLIP), "--out", str(tmp_path / "o.npz"), "--option", "max_num_hands=0")
    assert proc.returncode == 1 and "max_num_hands" in proc.stderr
