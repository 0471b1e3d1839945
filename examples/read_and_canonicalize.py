"""Read every bundled real recording, canonicalize what can be, and print a summary.

Run: .venv/bin/python examples/read_and_canonicalize.py
"""

from __future__ import annotations

from pathlib import Path

import rwsdk
from rwsdk.errors import CanonicalFrameError

ROOT = Path(__file__).resolve().parents[1]
RECORDINGS = [
    ROOT / "rwsdk" / "samples" / "mediapipe_right_hand" / "right_hand_keypoints.npy",  # MediaPipe keypoints
    ROOT / "tests" / "data" / "hot3d" / "P0003_c701bd11",  # HOT3D: two hands, six objects
    ROOT / "tests" / "data" / "bvh_cmu" / "131_01.bvh",  # CMU mocap body
    ROOT / "tests" / "data" / "aria_mps" / "hand_tracking_results_v2.csv",  # Aria MPS hand tracking
]


def main() -> None:
    for path in RECORDINGS:
        demo = rwsdk.load_demo(path)
        hands = ", ".join(f"{h.side} {h.num_valid}/{h.num_frames}" for h in demo.hands) or "none"
        print(f"{path.name}: reader={demo.provenance['reader']}, {demo.num_frames} frames at {demo.fps:.1f} Hz, hands: {hands}")
        try:
            _, frame = rwsdk.canonicalize(demo)
        except CanonicalFrameError as exc:  # e.g. Aria device-frame data without a device-to-world pose
            print(f"  not canonicalized: {exc}")
            continue
        print(f"  canonical frame by {frame.method!r} (hand={frame.dominant_hand}, object={frame.object})")


if __name__ == "__main__":
    main()
