"""Real-capture IK table: the arms on the bundled HOT3D and TACO takes (docs/embodiments/arms.md, "Real captures").

    .venv/bin/python benchmarks/arm_real_takes.py                      # the six 6/7-DoF arms, both takes, retimed
    .venv/bin/python benchmarks/arm_real_takes.py --arms panda ur5e --takes taco --no-filter --json-out t.json

Each (take, arm) is ``rwsdk.retarget(demo, arm, hand="right", retime=..., smoothing=...)`` with the built-in IK, and
its report (``rwsdk.retargeting.report_for``): frames within 2 mm and 20 mrad of the gripper target, limit-violation
and self-collision frames, the retimer's stretch, largest local factor and cap, the half turn and IK branch taken,
and the wall time of the call. The target (issue 16 item 4) is >= 98 % within, 0 limit violations, 0
self-collisions; the exit status is 1 when a 6/7-DoF arm misses it (SO-100, 5 DoF, is listed but not held to it).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
TAKES = {
    "hot3d": REPO / "tests/data/hot3d/P0003_c701bd11",
    "taco": REPO / "plugins/rwsdk-readers/tests/data/hoi_taco/taco_20231104_010.npz",
}
SIX = ("panda", "iiwa7", "xarm7", "ur5e", "kinova_gen3", "sawyer")
TARGET = 0.98


def measure(take: str, arm: str, retime: bool, smoothing: bool) -> dict[str, Any]:
    """One row: the report's counts and what the retimer and the branch choice did."""
    import rwsdk
    from rwsdk.retargeting import report_for

    with warnings.catch_warnings():  # TACO's mirrored MANO hand and the estimator's palm flip are UserWarnings
        warnings.simplefilter("ignore", UserWarning)
        demo = rwsdk.load_demo(TAKES[take])
        emb = rwsdk.get_embodiment(arm)
        start = time.perf_counter()
        traj = rwsdk.retarget(demo, emb, hand="right", retime=retime, smoothing=smoothing)
        seconds = time.perf_counter() - start
    rep = report_for(emb, traj)
    info = traj.metadata.get("retime") or {}
    within = rep["frames_within_2mm_20mrad"] / rep["frames"]
    return {
        "take": take,
        "arm": arm,
        "frames": rep["frames"],
        "within_2mm_20mrad": within,
        "limit_violations": rep["limit_violations"],
        "self_collisions": rep["self_collisions"],
        "retimed": bool(info.get("retimed", False)),
        "stretch": info.get("stretch", 1.0),
        "max_scale": info.get("max_scale", 1.0),
        "scale_cap": info.get("scale_cap"),
        "half_turn": traj.metadata.get("half_turn"),
        "anchor_branch": traj.metadata.get("anchor_branch"),
        "seconds": seconds,
        "meets_target": within >= TARGET and rep["limit_violations"] == 0 and rep["self_collisions"] == 0,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--arms", nargs="+", default=list(SIX), help="embodiment names (default: the six 6/7-DoF arms)")
    parser.add_argument("--takes", nargs="+", default=list(TAKES), choices=list(TAKES))
    parser.add_argument("--no-retime", action="store_true", help="solve at the source pace")
    parser.add_argument("--no-filter", action="store_true", help="no SE(3) smoothing of the gripper targets")
    parser.add_argument("--json-out", type=Path, help="write the rows as JSON")
    args = parser.parse_args(argv)
    rows = []
    print(f"{'take':6} {'arm':12} {'frames':>6} {'within':>7} {'lim':>4} {'coll':>4} {'stretch':>7} {'max':>5} "
          f"{'cap':>6} {'turn':>5} {'branch':>6} {'s':>6}")  # fmt: skip
    for take in args.takes:
        for arm in args.arms:
            r = measure(take, arm, not args.no_retime, not args.no_filter)
            rows.append(r)
            cap = "-" if r["scale_cap"] is None else f"{r['scale_cap']:.2f}"
            print(f"{take:6} {arm:12} {r['frames']:6d} {100 * r['within_2mm_20mrad']:6.1f}% {r['limit_violations']:4d} "
                  f"{r['self_collisions']:4d} {r['stretch']:7.2f} {r['max_scale']:5.2f} {cap:>6} {r['half_turn']!s:>5} "
                  f"{r['anchor_branch']!s:>6} {r['seconds']:6.2f}", flush=True)  # fmt: skip
    if args.json_out:
        args.json_out.write_text(json.dumps(rows, indent=2) + "\n")
    missed = [f"{r['take']}/{r['arm']}" for r in rows if r["arm"] in SIX and not r["meets_target"]]
    if missed:
        print(f"below the target (>= {TARGET:.0%} within, 0 limit violations, 0 self-collisions): {', '.join(missed)}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
