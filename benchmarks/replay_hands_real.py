"""Physical replay of the real TACO grasp on the dexterous hands and the arm + hand composite (issue 18 item 1).

    python benchmarks/replay_hands_real.py [--hands allegro-right ...] [--out hands.json] [--markdown]

The bundled take (rwsdk/samples/taco_20231104_010: a right hand picks up a roller, carries it ~0.19 m up, sets it
down) is reflected first (its 'right' MANO hand is a left hand's mirror image: rwsdk.embodiments.hand.reflect),
canonicalized, retargeted with contact-aware retargeting (``contact=True``) and replayed in MuJoCo with
``mode="physics"`` and ``hold_rot_tol=0.3`` (rwsdk_mujoco.hand_physics: floating force-limited wrist or the
composite's arm, finger servos from the spec's [sim], the roller a free body from its mesh, no weld, the
object-following step on; ``--no-follow`` replays the retargeted wrist as it is). Per embodiment:
success, the failure reason, the end-of-hold object error (position / rotation against the human's roller), the
simulated and the human's lift, the final (set-down) error, the palm clearance and the grasp-closure step applied,
and the seconds (retarget + replay) on this machine. ``--markdown`` prints the docs/embodiments/hands.md table.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from importlib.resources import files
from pathlib import Path

import rwsdk
from rwsdk.embodiments.hand.reflect import reflected
from rwsdk.plugins.registry import get_plugin

TAKE = files("rwsdk") / "samples" / "taco_20231104_010" / "taco_20231104_010.npz"
HANDS = ("allegro-right", "shadow-right", "inspire-right", "ability-right", "dex3-right", "ur5e-inspire-right")


def taco_demo() -> rwsdk.HOIDemo:
    """The bundled TACO take, reflected (a right hand of its label) and canonical."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the reader's mirrored-hand note
        return rwsdk.canonicalize(reflected(rwsdk.load_demo(str(TAKE))))[0]


def replay_one(demo: rwsdk.HOIDemo, name: str) -> dict:
    emb = rwsdk.get_embodiment(name)
    t0 = time.perf_counter()
    traj = rwsdk.retarget(demo, emb, contact=True)
    rep = get_plugin("simulator", "mujoco").replay(emb, traj, demo, mode="physics", hold_rot_tol=0.3)
    hold = rep.holds[0] if rep.holds else {}
    return {
        "embodiment": name, "success": rep.success, "reason": rep.reason, "grasp_frames": list(rep.grasp_frames),
        "hold_pos_error_m": hold.get("pos_error"), "hold_rot_error_rad": hold.get("rot_error"),
        "sim_lift_m": hold.get("sim_lift"), "human_lift_m": hold.get("human_lift"),
        "final_pos_error_m": rep.object_pos_error, "dropped": rep.dropped, "hand": rep.hand,
        "seconds": time.perf_counter() - t0,
    }  # fmt: skip


def following(r: dict) -> str:
    fo = r["hand"].get("object_following") or {}
    if not fo.get("frames"):
        return "none"
    return f"{fo['shift_max_m']:.3f} m / {fo['turn_max_rad']:.2f} rad"


def markdown(rows: list[dict]) -> str:
    out = [
        "| embodiment | success | end of hold: position / rotation | lift sim / human | set-down (final) | palm clearance "
        "| object following: shift / turn | failure reason |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        f = lambda v, d=3: "-" if v is None else f"{v:.{d}f}"  # noqa: E731
        out.append(
            f"| {r['embodiment']} | {'yes' if r['success'] else 'no'} | {f(r['hold_pos_error_m'])} m / "
            f"{f(r['hold_rot_error_rad'], 2)} rad | {f(r['sim_lift_m'])} / {f(r['human_lift_m'])} m | "
            f"{f(r['final_pos_error_m'])} m | {f(r['hand'].get('palm_clearance_max_m'))} m | {following(r)} | "
            f"{r['reason'] or '-'} |"
        )
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hands", nargs="+", default=list(HANDS))
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--no-follow", action="store_true", help="turn the object-following step off")
    args = ap.parse_args()
    if args.no_follow:
        from rwsdk_mujoco import hand_physics

        hand_physics.FOLLOW = False
    demo = taco_demo()
    rows = []
    for name in args.hands:
        r = replay_one(demo, name)
        rows.append(r)
        print(f"{name:20s} {'ok  ' if r['success'] else 'FAIL'} hold {r['hold_pos_error_m']:.3f} m / "
              f"{r['hold_rot_error_rad']:.2f} rad, lift {r['sim_lift_m']:.3f}/{r['human_lift_m']:.3f} m, "
              f"final {r['final_pos_error_m']:.3f} m, {r['seconds']:.0f} s | {r['reason']}", flush=True)  # fmt: skip
    hands = [r for r in rows if r["embodiment"] != "ur5e-inspire-right"]
    print(f"TACO: {sum(r['success'] for r in hands)}/{len(hands)} hands follow the human's roller")
    if args.markdown:
        print(markdown(rows))
    if args.out is not None:
        args.out.write_text(json.dumps(rows, indent=2, default=str))


if __name__ == "__main__":
    main()
