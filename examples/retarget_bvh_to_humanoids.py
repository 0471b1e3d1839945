"""Whole-body retargeting of a real CMU BVH walk to every installed humanoid, with the humanoid metrics.

Run: .venv/bin/python examples/retarget_bvh_to_humanoids.py [BVH] [OUT_DIR]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import rwsdk
from rwsdk.retargeting import expand_embodiments

REPO = Path(__file__).resolve().parents[1]


def main(bvh: Path, out: Path) -> None:
    canon, frame = rwsdk.canonicalize(rwsdk.load_demo(bvh, reader="bvh"))
    print(f"{canon.num_frames} frames, canonical frame by {frame.method!r}")
    for name in expand_embodiments(["all-humanoids"]):
        robot = rwsdk.get_embodiment(name)
        traj = robot.retarget(canon)  # feet locked in contact, floor, self-collision avoided
        rwsdk.save(traj, out / f"{name}.npz")
        m = traj.metadata["humanoid_metrics"]
        print(json.dumps({"embodiment": name, "solver_ms_per_frame": round(traj.metadata["solver_ms_per_frame"], 3),
                          **{k: m[k] for k in ("keypoint_error_mean_m", "foot_sliding_m_per_contact_frame",
                                               "max_ground_penetration_m", "self_collision_frames")}}))  # fmt: skip


if __name__ == "__main__":
    args = sys.argv[1:]
    main(Path(args[0]) if args else REPO / "tests" / "data" / "bvh_cmu" / "131_01.bvh",
         Path(args[1]) if len(args) > 1 else Path("rwsdk-example-out"))  # fmt: skip
