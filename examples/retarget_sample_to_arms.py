"""The main job as a library user writes it: a pick-and-place demo to two arms, with reports.

Run: .venv/bin/python examples/retarget_sample_to_arms.py [OUT_DIR]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import rwsdk
from rwsdk.retargeting import report_for


def main(out: Path) -> None:
    demo = rwsdk.load_sample("pick_and_place")  # synthetic, built from real MediaPipe hand shapes
    canon, frame = rwsdk.canonicalize(demo)
    print(f"{demo.num_frames} frames, canonical frame by {frame.method!r}; segments: {[s.label for s in canon.segments]}")
    for name in ("panda", "ur5e"):
        arm = rwsdk.get_embodiment(name)
        traj = rwsdk.retarget(canon, arm, hand="right", ik_backend="builtin")
        rwsdk.save(traj, out / f"{name}.npz")
        report = report_for(arm, traj)
        print(
            json.dumps({k: report[k] for k in ("embodiment", "converged_frames", "frames", "max_pos_err_m", "gripper_switches")})
        )


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("rwsdk-example-out"))
