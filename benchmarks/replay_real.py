"""Physical replay of the bundled real captures on the seven arms (issue 16 item 5): the docs/simulation.md table.

    python benchmarks/replay_real.py [--arms panda iiwa7 ...] [--no-site] [--site-approach surface]
                                     [--close-lead 0.3] [--out real.json]

For each take (the TACO roller pick, the HOT3D excerpt) and arm: retarget with retiming and robowheel_grasp's
``grasp_site=True`` (``--no-site``: the hand-derived grasp; ``--close-lead``: its ``site_close_lead``, default the
estimator's 0.3 s), replay in MuJoCo physics mode (no weld) with ``hold_rot_tol=0.3``, and print success, the
failure reason, IK convergence, and per hold the human's and the simulated lift and the end-of-hold position /
rotation error (rwsdk_mujoco.follow). Each trajectory is replayed twice in the same run: with the closed-loop
set-down (rwsdk_mujoco.setdown, the default) and with the set-down played as planned (``setdown_speed=0``, the
replay before it), so the line says what the closed loop changes. Seconds per arm: ~5-30 on two shared cores
(panda's and so100's retargets are the slowest).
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


def replay_one(demo: rwsdk.HOIDemo, arm: str, site: bool, approach: str = "human", lead: float | None = None) -> dict:
    emb = rwsdk.get_embodiment(arm)
    t0 = time.perf_counter()
    opts = {"grasp_site": True, "site_approach": approach} if site else {}
    if site and lead is not None:
        opts["site_close_lead"] = lead
    traj = rwsdk.retarget(demo, emb, retime=True, estimator_options=opts)
    sim = get_plugin("simulator", "mujoco")
    rep = sim.replay(emb, traj, demo, mode="physics", hold_rot_tol=0.3)
    open_loop = sim.replay(emb, traj, demo, mode="physics", hold_rot_tol=0.3, setdown_speed=0.0)
    return {
        "arm": arm, "success": rep.success, "reason": rep.reason, "ik_converged": float(traj.converged.mean()),
        "final_pos_error_m": rep.object_pos_error, "slip_events": rep.slip_events, "holds": list(rep.holds),
        "setdown": list(rep.setdown), "open_loop_success": open_loop.success, "open_loop_reason": open_loop.reason,
        "open_loop_final_pos_error_m": open_loop.object_pos_error, "seconds": time.perf_counter() - t0,
    }  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arms", nargs="+", default=list(ARMS))
    ap.add_argument("--takes", nargs="+", default=list(TAKES), choices=list(TAKES))
    ap.add_argument("--no-site", dest="site", action="store_false", help="the hand-derived grasp (no grasp_site)")
    ap.add_argument("--site-approach", choices=("human", "surface"), default="human", help="robowheel_grasp site_approach")
    ap.add_argument("--close-lead", type=float, default=None, help="robowheel_grasp site_close_lead [s] (default: its own)")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    rows = []
    for take in args.takes:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the TACO take's mirrored-hand note, gripper_pose's palm-normal flip
            demo = rwsdk.canonicalize(rwsdk.load_demo(TAKES[take]))[0]
            for arm in args.arms:
                r = {"take": take, **replay_one(demo, arm, args.site, args.site_approach, args.close_lead)}
                rows.append(r)
                held = "; ".join(
                    f"lift {h['sim_lift']:.3f}/{h['human_lift']:.3f} m, end {h['pos_error']:.3f} m {h['rot_error']:.3f} rad"
                    for h in r["holds"]
                )
                down = "; ".join(
                    f"set-down from {e['from_frame']}: corrected {e['correction_pos']:.3f} m / {e['correction_rot']:.2f} rad, "
                    f"touch {e['touch_frame']}, release {e['release_frame']}, waited {e['waited_s']:.2f} s" if not e["reason"]
                    else f"set-down open loop ({e['reason']})" for e in r["setdown"]
                )  # fmt: skip
                ol = "ok" if r["open_loop_success"] else f"FAIL ({r['open_loop_reason']})"
                print(f"{take:12s} {arm:12s} {'ok  ' if r['success'] else 'FAIL'} IK {r['ik_converged']:.0%} "
                      f"final {r['final_pos_error_m']:.3f} m | {held or 'no hold'} | {r['reason']}\n"
                      f"{'':25s} {down or 'no set-down'} | open loop: {ol}, final {r['open_loop_final_pos_error_m']:.3f} m",
                      flush=True)  # fmt: skip
    for take in args.takes:
        mine = [r for r in rows if r["take"] == take]
        n, n_open = sum(r["success"] for r in mine), sum(r["open_loop_success"] for r in mine)
        print(f"{take}: {n}/{len(mine)} arms succeed with the closed-loop set-down, {n_open}/{len(mine)} open loop")
    if args.out is not None:
        args.out.write_text(json.dumps(rows, indent=2, default=str))


if __name__ == "__main__":
    main()
