"""Kept rate of each augmenter on the bundled real takes (docs/data_engine.md, "Augmentation on real takes").

    .venv/bin/python benchmarks/augment_real.py                                  # panda, both takes, physics
    .venv/bin/python benchmarks/augment_real.py --arms panda ur5e --takes taco --mode weld --json-out k.json
    .venv/bin/python benchmarks/augment_real.py --grasp-site                     # robowheel_grasp grasp_site=True

Per take: the canonical demo, then ``hand_mirror``, ``trajectory`` (``--count`` draws, seed 0, 5 cm / 0.3 rad) and
``object_swap`` (``--k`` substitutes, no replay check inside); an augmenter that refuses the take is listed with
its reason (``AugmentationRejected``). Every demo (the original too) is retargeted to each arm with retiming on
(as ``rwsdk run``) and replayed in MuJoCo (``rwsdk_augment.replay_outcomes``, ``--mode``; ``hold_rot_tol`` 0.3 as
the real-capture table of docs/simulation.md); kept = the replay succeeded. Prints one line per (take, arm,
augmenter): kept / made and the distinct failure reasons, and the wall time.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from collections import Counter
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
TAKES = {
    "taco": REPO / "plugins/rwsdk-readers/tests/data/hoi_taco/taco_20231104_010.npz",
    "hot3d": REPO / "tests/data/hot3d/P0003_c701bd11",
}


def augmented(demo: Any, count: int, k: int) -> dict[str, Any]:
    """augmenter -> list of demos, or the refusal reason (str)."""
    from rwsdk_augment import AugmentationRejected

    import rwsdk

    out: dict[str, Any] = {"original": [demo]}
    calls = {
        "hand_mirror": {},
        "trajectory": {"count": count, "seed": 0, "xy_range": 0.05, "yaw_range": 0.3},
        "object_swap": {"k": k, "replay_check": False},
    }
    for name, options in calls.items():
        try:
            out[name] = rwsdk.get_plugin("augmenter", name).augment(demo, **options)
        except AugmentationRejected as exc:
            out[name] = exc.reason
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arms", nargs="+", default=["panda"])
    ap.add_argument("--takes", nargs="+", default=list(TAKES), choices=list(TAKES))
    ap.add_argument("--mode", default="physics", choices=["auto", "physics", "weld"])
    ap.add_argument("--count", type=int, default=4, help="trajectory draws per take")
    ap.add_argument("--k", type=int, default=3, help="object_swap substitutes per take")
    ap.add_argument("--grasp-site", action="store_true", help="robowheel_grasp grasp_site=True for the retargeting")
    ap.add_argument("--json-out", type=Path)
    args = ap.parse_args(argv)

    from rwsdk_augment import replay_outcomes

    import rwsdk

    rows = []
    for take in args.takes:
        with warnings.catch_warnings():  # TACO's mirrored MANO hand and the estimator's palm flip are UserWarnings
            warnings.simplefilter("ignore", UserWarning)
            demo = rwsdk.canonicalize(rwsdk.load_demo(TAKES[take]))[0]
            made = augmented(demo, args.count, args.k)
        for arm in args.arms:
            for name, demos in made.items():
                t0 = time.perf_counter()
                if isinstance(demos, str):
                    row = {"take": take, "arm": arm, "augmenter": name, "made": 0, "kept": 0, "rejected": demos}
                else:
                    retarget = {"retime": True}
                    if args.grasp_site:
                        retarget["estimator_options"] = {"grasp_site": True}
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", UserWarning)
                        outs = replay_outcomes(demos, arm, mode=args.mode, retarget_options=retarget,
                                               replay_options={"hold_rot_tol": 0.3})  # fmt: skip
                    reasons = Counter(o.reason for o in outs if not o.kept)
                    row = {
                        "take": take, "arm": arm, "augmenter": name, "made": len(outs), "kept": sum(o.kept for o in outs),
                        "modes": sorted({o.report.mode for o in outs if o.report is not None}), "reasons": dict(reasons),
                    }  # fmt: skip
                row["seconds"] = round(time.perf_counter() - t0, 1)
                rows.append(row)
                kept = f"{row.get('kept')}/{row.get('made')} kept {row.get('reasons') or ''}"
                what = f"rejected: {row['rejected']}" if "rejected" in row else kept
                print(f"{take:6s} {arm:12s} {name:12s} {what}  ({row['seconds']} s)", flush=True)
    if args.json_out:
        args.json_out.write_text(json.dumps({"mode": args.mode, "grasp_site": args.grasp_site, "rows": rows}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
