"""Video hand estimator benchmark: the whole dex-retargeting hand video against its recorded keypoints.

    .venv/bin/python benchmarks/video_hands.py                       # needs ../shared/data (not in the repo)
    .venv/bin/python benchmarks/video_hands.py --cold-build          # also times building the env from scratch
    .venv/bin/python benchmarks/video_hands.py --json-out video_hands.json

Runs ``rwsdk_mediapipe.estimate_video`` on ``human_hand_video.mp4`` (1280x720, 30 fps, 621 frames)
and compares the right-hand track with ``right_hand_keypoints.npy`` (the keypoints recorded with it,
wrist-relative in a MANO-convention wrist frame): per-frame Kabsch rotation about the wrist, then the
mean distance over the 21 joints [mm]; also the bone-length error (rotation-free) and the fraction
of frames with a detection. ``--cold-build`` builds the isolated environment in a fresh temporary
cache directory with pip's cache off (``PIP_NO_CACHE_DIR``), as a CI machine that starts empty would.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np
from rwsdk_mediapipe import ensure_environment, estimate_video
from rwsdk_mediapipe.compare import bone_lengths, wrist_aligned_errors

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "hand_keypoints_mediapipe"


def cold_build_seconds() -> float:
    """Seconds to build the environment into an empty cache with pip's download cache off."""
    old = os.environ.get("PIP_NO_CACHE_DIR")
    os.environ["PIP_NO_CACHE_DIR"] = "1"
    try:
        with tempfile.TemporaryDirectory(prefix="rwsdk-cold-env-") as tmp:
            start = time.perf_counter()
            ensure_environment(cache_dir=tmp)
            return time.perf_counter() - start
    finally:
        if old is None:
            os.environ.pop("PIP_NO_CACHE_DIR")
        else:
            os.environ["PIP_NO_CACHE_DIR"] = old


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--model-complexity", type=int, default=1)
    ap.add_argument("--cold-build", action="store_true")
    ap.add_argument("--json-out", type=Path)
    args = ap.parse_args()
    video, ref_path = args.data / "human_hand_video.mp4", args.data / "right_hand_keypoints.npy"
    if not video.is_file():
        raise SystemExit(f"{video} not found: this benchmark needs the shared data folder (pass --data)")
    result: dict = {"machine": platform.processor() or platform.machine(), "cpus": os.cpu_count()}
    if args.cold_build:
        result["cold_env_build_s"] = round(cold_build_seconds(), 1)
    ensure_environment()  # warm: not part of the per-frame time
    start = time.perf_counter()
    demo = estimate_video(video, model_complexity=args.model_complexity, progress=True)
    wall = time.perf_counter() - start
    ref = np.load(ref_path)
    hand = demo.hand("right")
    err = wrist_aligned_errors(hand.keypoints, ref)
    per_frame = np.nanmean(err, axis=1)
    bl = np.abs(bone_lengths(hand.keypoints) - bone_lengths(ref))
    result |= {
        "video": str(video),
        "frames": demo.num_frames,
        "sides_found": [h.side for h in demo.hands],
        "detected_fraction_right": round(hand.num_valid / demo.num_frames, 4),
        "mean_joint_error_mm": round(1e3 * float(np.nanmean(err)), 3),
        "median_frame_error_mm": round(1e3 * float(np.nanmedian(per_frame)), 3),
        "p95_frame_error_mm": round(1e3 * float(np.nanpercentile(per_frame, 95)), 3),
        "max_frame_error_mm": round(1e3 * float(np.nanmax(per_frame)), 3),
        "mean_bone_length_error_mm": round(1e3 * float(np.nanmean(bl)), 3),
        "worker_ms_per_frame": demo.provenance["ms_per_frame"],
        "total_ms_per_frame": round(1e3 * wall / demo.num_frames, 2),
        "model_complexity": args.model_complexity,
        "mediapipe_version": demo.provenance["mediapipe_version"],
    }
    print(json.dumps(result, indent=1))
    if args.json_out:
        args.json_out.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
