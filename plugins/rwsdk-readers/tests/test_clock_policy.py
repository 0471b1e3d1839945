"""The readers' shared timestamp policy (rwsdk.core.clock.check_clock) and each reader's use of it,
on crafted clocks: pairs of near-simultaneous samples, duplicates, jitter, gaps and rates above 1 kHz."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from rwsdk_readers.aria_mps import AriaMpsReader
from rwsdk_readers.bvh import BvhReader
from rwsdk_readers.mediapipe_npy import MediaPipeKeypointsReader
from rwsdk_readers.smplh import SmplhJointsReader

from rwsdk.core.clock import MAX_RATE_HZ, check_clock
from rwsdk.errors import FileFormatError, ValidationError

REPO = Path(__file__).resolve().parents[3]
HOT3D_HANDS = REPO / "tests" / "data" / "hot3d" / "P0003_c701bd11" / "umetrack_hand_pose_trajectory.jsonl"
ARIA = REPO / "tests" / "data" / "aria_mps" / "wrist_and_palm_poses.csv"
KEYPOINTS = REPO / "rwsdk" / "samples" / "mediapipe_right_hand" / "right_hand_keypoints.npy"
BVH = REPO / "plugins" / "rwsdk-readers" / "tests" / "test_bvh.py"


def pairs(n: int = 20, period: float = 1 / 30, lag: float = 90e-6) -> np.ndarray:
    """Two streams merged: each instant twice, ``lag`` apart (HOT3D's RGB and SLAM cameras)."""
    t = np.arange(n) * period
    return np.sort(np.r_[t, t + lag])


def test_regular_jittered_and_gappy_clocks_pass_with_a_note() -> None:
    rng = np.random.default_rng(0)
    regular = np.arange(100) / 30.0
    assert check_clock("x", regular).startswith("clock: 100 frames, nominal step 33.33 ms (30 Hz")
    jitter = regular + rng.uniform(-0.008, 0.008, 100)  # +-8 ms on 33 ms: a webcam's jitter
    check_clock("x", jitter)
    gaps = np.delete(regular, np.r_[10:20, 40:45, 70])  # dropped frames are real time
    assert "steps 33.33-366.7 ms" in check_clock("x", gaps)
    assert check_clock("x", [5.0]) == "clock: 1 frame, no step to check"


def test_pairs_duplicates_backwards_and_fast_clocks_are_refused_naming_the_frames() -> None:
    raw = np.array([json.loads(x)["timestamp_ns"] for x in HOT3D_HANDS.read_text().splitlines()]) * 1e-9
    with pytest.raises(FileFormatError, match=r"irregular clock, frame 0 and frame 1 are 0.09081 ms apart.*34 of 67 steps"):
        check_clock(HOT3D_HANDS, raw)  # the HOT3D files' raw timestamps (the reader groups them first)
    with pytest.raises(FileFormatError, match=r"f.csv: timestamps: irregular clock, line 2 and line 3 are 2 ms apart.*hint here"):
        check_clock("f.csv", pairs(lag=0.002), label=lambda i: f"line {i + 2}", hint="hint here")
    t = np.arange(10) / 30.0
    with pytest.raises(FileFormatError, match=r"frame 3 and frame 4 are duplicate .* 1 non-increasing"):
        check_clock("x", np.r_[t[:4], t[3:]])
    with pytest.raises(FileFormatError, match=r"frame 5 and frame 6 are backwards"):
        check_clock("x", np.r_[t[:6], t[4], t[7:]])
    with pytest.raises(FileFormatError, match=r"nominal step 0.5 ms implies 2000 Hz, above 1000 Hz"):
        check_clock("x", np.arange(50) * 5e-4)
    check_clock("x", np.arange(50) / MAX_RATE_HZ)  # exactly 1 kHz is allowed
    with pytest.raises(FileFormatError, match=r"frame 2 is nan \(not finite\)"):
        check_clock("x", [0.0, 0.1, np.nan])


def test_mediapipe_npz_refuses_pairs_and_duplicates_accepts_jitter(tmp_path: Path) -> None:
    kp = np.load(KEYPOINTS)[:40]
    reader = MediaPipeKeypointsReader()
    p = tmp_path / "hand.npz"
    np.savez(p, keypoints=kp, timestamps=pairs())
    with pytest.raises(FileFormatError, match=r"hand.npz: timestamps: irregular clock, frame 0 and frame 1"):
        reader.read(p)
    t = np.arange(40) / 30.0
    np.savez(p, keypoints=kp, timestamps=np.r_[t[:5], t[4], t[6:]])
    with pytest.raises(FileFormatError, match=r"not strictly increasing at frame 5"):
        reader.read(p)
    np.savez(p, keypoints=kp, timestamps=t + np.random.default_rng(1).uniform(-0.005, 0.005, 40))
    assert "clock: 40 frames" in reader.read(p).provenance["conversions"][1]
    np.save(tmp_path / "x.npy", kp)
    assert reader.read(tmp_path / "x.npy", fps=MAX_RATE_HZ).num_frames == 40
    with pytest.raises(ValidationError, match=r"fps"):
        reader.read(tmp_path / "x.npy", fps=2000)


def aria_rows(times_us: np.ndarray | None = None) -> list[str]:
    rows = ARIA.read_text().splitlines()
    if times_us is None:
        return rows
    out = [rows[0]]
    for r, t in zip(rows[1 : len(times_us) + 1], times_us):
        out.append(",".join([str(int(t))] + r.split(",")[1:]))
    return out


def test_aria_mps_refuses_pairs_and_accepts_jitter(tmp_path: Path) -> None:
    p = tmp_path / "wrist_and_palm_poses.csv"
    t0 = float(aria_rows()[1].split(",")[0])
    p.write_text("\n".join(aria_rows(t0 + pairs(30, 0.1, 0.003) * 1e6)) + "\n")
    with pytest.raises(
        FileFormatError, match=r"wrist_and_palm_poses.csv: timestamps: irregular clock, line 2 and line 3 are 3 ms"
    ):
        AriaMpsReader().read(p)
    jitter = t0 + (np.arange(60) * 0.1 + np.random.default_rng(2).uniform(-0.01, 0.01, 60)) * 1e6
    p.write_text("\n".join(aria_rows(jitter)) + "\n")
    demo = AriaMpsReader().read(p)
    assert demo.num_frames == 60 and any(c.startswith("clock: 60 frames") for c in demo.provenance["conversions"])


def test_bvh_and_smplh_clocks_from_a_rate_refuse_more_than_1_khz(tmp_path: Path) -> None:
    small = BVH.read_text().split('SMALL = """', 1)[1].split('"""', 1)[0]
    p = tmp_path / "fast.bvh"
    p.write_text(small.replace("Frame Time: 0.5", "Frame Time: 0.0001"))
    with pytest.raises(FileFormatError, match=r"fast.bvh: timestamps: .* implies 10000 Hz.*Frame Time 0.0001 s"):
        BvhReader().read(p)
    p.write_text(small)
    assert any(c.startswith("clock: 2 frames, nominal step 500 ms") for c in BvhReader().read(p).provenance["conversions"])
    z = tmp_path / "body.npz"
    joints = np.zeros((5, 52, 3))
    np.savez(z, joints=joints, fps=5000.0)
    with pytest.raises(FileFormatError, match=r"body.npz: timestamps: .* implies 5000 Hz"):
        SmplhJointsReader().read(z)
    np.savez(z, joints=joints, fps=120.0)
    assert "clock: 5 frames, nominal step 8.333 ms (120 Hz" in SmplhJointsReader().read(z).provenance["conversions"][-1]


def test_aria_mps_refuses_a_garbage_timestamp_as_an_absurd_gap(tmp_path: Path) -> None:
    """One corrupt last row (1e23 us) used to load as a 3-billion-year pause; resampling would then allocate it."""
    p = tmp_path / "wrist_and_palm_poses.csv"
    t0 = float(aria_rows()[1].split(",")[0])
    t = t0 + np.arange(30) * 0.1e6
    t[-1] = 1e23
    p.write_text("\n".join(aria_rows(t)) + "\n")
    with pytest.raises(FileFormatError, match=r"line 30 and line 31 are 1e\+17 s apart .* longer than 3600 s"):
        AriaMpsReader().read(p)
    hour_pause = t0 + np.r_[np.arange(20) * 0.1, 1.9 + 3599.0 + np.arange(10) * 0.1] * 1e6  # just under an hour
    p.write_text("\n".join(aria_rows(hour_pause)) + "\n")
    assert AriaMpsReader().read(p).num_frames == 30
