"""Physical replay of the bundled real captures on the seven arms (issue 16 item 5): the docs/simulation.md table.

    python benchmarks/replay_real.py [--arms panda iiwa7 ...] [--no-site] [--site-approach surface] [--out real.json]

For each take (the TACO roller pick, the HOT3D excerpt) and arm: retarget with retiming and robowheel_grasp's
``grasp_site=True`` (``--no-site``: the hand-derived grasp), replay in MuJoCo physics mode (no weld) with
``hold_rot_tol=0.3``, and print success, the failure reason, IK convergence, and per hold the human's and the
simulated lift and the end-of-hold position / rotation error (rwsdk_mujoco.follow). Seconds per arm: ~5-30 on
two shared cores (panda's retarget is the slowest).
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path

import rwsdk
from rwsdk.plugins.registry import get_plugin

ROOT = Path(__file__).resolve().parents[1]
TAKES = {
    "taco_roller": ROOT / "plugins" / "rwsdk-readers" / "tests" / "data" / "hoi_taco" / "taco_20231104_010.npz",
    "hot3d_P0003": ROOT / "tests" / "data" / "hot3d" / "P0003_c701bd11",
}
ARMS = ("panda", "iiwa7", "so100", "xarm7", "ur5e", "kinova_gen3", "sawyer")


def replay_one(demo: rwsdk.HOIDemo, arm: str, site: bool, approach: str = "human") -> dict:
    emb = rwsdk.get_embodiment(arm)
    t0 = time.perf_counter()
    opts = {"grasp_site": True, "site_approach": approach} if site else {}
    traj = rwsdk.retarget(demo, emb, retime=True, estimator_options=opts)
    rep = get_plugin("simulator", "mujoco").replay(emb, traj, demo, mode="physics", hold_rot_tol=0.3)
    return {
        "arm": arm, "success": rep.success, "reason": rep.reason, "ik_converged": float(traj.converged.mean()),
        "final_pos_error_m": rep.object_pos_error, "slip_events": rep.slip_events, "holds": list(rep.holds),
        "seconds": time.perf_counter() - t0,
    }  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arms", nargs="+", default=list(ARMS))
    ap.add_argument("--takes", nargs="+", default=list(TAKES), choices=list(TAKES))
    ap.add_argument("--no-site", dest="site", action="store_false", help="the hand-derived grasp (no grasp_site)")
    ap.add_argument("--site-approach", choices=("human", "surface"), default="human", help="robowheel_grasp site_approach")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    rows = []
    for take in args.takes:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the TACO take's mirrored-hand note, gripper_pose's palm-normal flip
            demo = rwsdk.canonicalize(rwsdk.load_demo(TAKES[take]))[0]
            for arm in args.arms:
                r = {"take": take, **replay_one(demo, arm, args.site, args.site_approach)}
                rows.append(r)
                held = "; ".join(
                    f"lift {h['sim_lift']:.3f}/{h['human_lift']:.3f} m, end {h['pos_error']:.3f} m {h['rot_error']:.3f} rad"
                    for h in r["holds"]
                )
                print(f"{take:12s} {arm:12s} {'ok  ' if r['success'] else 'FAIL'} IK {r['ik_converged']:.0%} "
                      f"final {r['final_pos_error_m']:.3f} m | {held or 'no hold'} | {r['reason']}", flush=True)  # fmt: skip
    n = sum(r["success"] for r in rows if r["take"] == "taco_roller")
    if "taco_roller" in args.takes:
        print(f"TACO: {n}/{sum(r['take'] == 'taco_roller' for r in rows)} arms follow the human's roller")
    if args.out is not None:
        args.out.write_text(json.dumps(rows, indent=2, default=str))


if __name__ == "__main__":
    main()
