"""``rwsdk replay``: replay demos on one or more embodiments in a simulator plugin; success table + JSON.

Demos are files (``PATH``, any reader) and / or generated pick-and-place demos (``--generate N``:
seeds ``--seed0`` .. ``--seed0 + N - 1``). Each demo is canonicalized, retargeted to every embodiment and
replayed; the table is task x embodiment, ``successes/trials`` with the simulator mode each arm used.

Arms are retargeted with ``retime=True`` (:mod:`rwsdk.embodiments.arm.retime`): where the joint velocity
limits make an arm lag behind reachable targets, its trajectory is slowed down there and the simulator
plays it against the demo through ``metadata["source_time"]``. The table says how many demos of a cell
were retimed and the largest stretch (``retimed 2, max 1.45x``); ``--no-retime`` turns it off.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

REFINE = {"align_closing": True, "approach_straight": True}  # robowheel_grasp options behind --refine-grasp


def register(sub: Any) -> None:
    """Add the ``replay`` sub-command to argparse sub-parsers ``sub``."""
    p = sub.add_parser("replay", help="replay retargeted demos in a simulator and print the success table")
    p.add_argument("paths", nargs="*", type=Path, help="demo files (any reader)")
    p.add_argument(
        "--embodiment", "-e", action="append", default=None, help="embodiment name or all-arms (repeatable; default all-arms)"
    )
    p.add_argument("--generate", type=int, default=0, metavar="N", help="also replay N generated pick-and-place demos")
    p.add_argument("--seed0", type=int, default=0, help="first seed of the generated demos")
    p.add_argument("--speed", type=float, default=1.0, help="speed of the generated demos")
    p.add_argument(
        "--object-size", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"),
        help="box extents [m] of the generated demos (default 0.05 0.05 0.08)",
    )  # fmt: skip
    p.add_argument(
        "--grasp", choices=("whole_hand", "finger_only"), default="whole_hand",
        help="hand shape of the generated demos (finger_only: a pinch)",
    )  # fmt: skip
    p.add_argument("--simulator", default="mujoco", help="simulator plugin (default mujoco)")
    p.add_argument("--mode", default="auto", help="simulator mode (mujoco: auto, physics, weld, kinematic)")
    p.add_argument("--reader", default=None, help="reader plugin for PATHs (default: sniffed)")
    p.add_argument("--out", type=Path, default=None, help="write the table and every episode report as JSON here")
    p.add_argument("--json", action="store_true", help="print the JSON document instead of the table")
    p.add_argument(
        "--refine-grasp", action="store_true",
        help="arms: close across the object's narrowest width and approach each grasp straight along the gripper's "
        "approach axis (robowheel_grasp align_closing / approach_straight; helps pinch demos)",
    )  # fmt: skip
    p.add_argument(
        "--grasp-site", action="store_true",
        help="arms: close across the held object's local thin part where the hand touches its mesh (robowheel_grasp "
        "grasp_site; for real captures such as the TACO take, docs/estimators/grasp.md)",
    )  # fmt: skip
    p.add_argument(
        "--hold-rot-tol", type=float, default=None, metavar="RAD",
        help="also bound the object's rotation against the human's at the end of each hold (e.g. 0.3; default: reported, "
        "not checked)",
    )  # fmt: skip
    p.add_argument(
        "--no-retime", dest="retime", action="store_false",
        help="do not slow arm trajectories down where the joint velocity limits bind (default: retime when needed)",
    )  # fmt: skip
    p.set_defaults(func=cmd_replay)


SPEED_RANGE = (0.1, 10.0)
"""``--speed`` of the generated demos: 4.1 s / speed long at 30 fps (10: 12 frames; 0.1: 41 s)."""


def _demos(args: argparse.Namespace) -> list[tuple[str, str, Any]]:
    """(task, episode id, canonical demo) per demo."""
    from rwsdk.canonical import canonicalize
    from rwsdk.errors import ValidationError
    from rwsdk.loading import load_demo
    from rwsdk.synthetic import generate_pick_and_place

    if args.generate < 0:
        raise ValidationError("--generate", "a count >= 0", str(args.generate))
    if args.generate and not SPEED_RANGE[0] <= args.speed <= SPEED_RANGE[1]:  # 1e9: one frame; 1e-9: 890 GiB of frames
        raise ValidationError("--speed", f"a time scale in [{SPEED_RANGE[0]}, {SPEED_RANGE[1]}]", repr(args.speed))
    out = []
    for path in args.paths:
        demo = load_demo(path, reader=args.reader)
        out.append((path.stem, str(path), demo if demo.frame == "canonical" else canonicalize(demo)[0]))
    size = {} if args.object_size is None else {"object_size": tuple(args.object_size)}
    size["grasp"] = args.grasp
    for seed in range(args.seed0, args.seed0 + args.generate):
        demo = canonicalize(generate_pick_and_place(seed=seed, speed=args.speed, **size))[0]
        label = f"generated seed={seed} speed={args.speed} grasp={args.grasp}"
        label += f" size={tuple(args.object_size)}" if args.object_size is not None else ""
        out.append(("pick_and_place", label, demo))
    if not out:
        raise ValidationError("rwsdk replay", "demo PATHs or --generate N > 0", "nothing to replay")
    return out


def run_table(args: argparse.Namespace) -> dict[str, Any]:
    """Replay every demo on every embodiment; the JSON document (table + episodes)."""
    from rwsdk.errors import RwsdkError
    from rwsdk.plugins import has_capability
    from rwsdk.plugins.registry import get_plugin
    from rwsdk.retargeting import expand_embodiments, get_embodiment, retarget

    sim = get_plugin("simulator", args.simulator)
    names = expand_embodiments(args.embodiment or ["all-arms"])
    episodes: list[dict[str, Any]] = []
    cells: dict[tuple[str, str], dict[str, Any]] = {}
    for task, eid, demo in _demos(args):
        for name in names:
            empty = {"task": task, "embodiment": name, "successes": 0, "trials": 0, "modes": [], "retimed": 0, "stretch_max": 1.0}
            cell = cells.setdefault((task, name), empty)
            emb = get_embodiment(name)
            try:
                retime_opt = {"retime": True} if args.retime and has_capability(emb, "retime") else {}
                grasps = "gripper_actions" in getattr(type(emb), "consumes", frozenset())  # declared (rwsdk.actions)
                refine = dict(REFINE) if args.refine_grasp and grasps else {}  # options of the estimator that makes them
                if args.grasp_site and grasps:
                    refine = {k: v for k, v in refine.items() if k != "align_closing"} | {"grasp_site": True}
                traj = retarget(demo, emb, **retime_opt, estimator_options=refine)
                tol = {} if args.hold_rot_tol is None else {"hold_rot_tol": args.hold_rot_tol}
                rep = sim.replay(emb, traj, demo, mode=args.mode, **tol)
            except RwsdkError as exc:  # one embodiment the simulator cannot run must not hide the others
                cell["error"] = f"{type(exc).__name__}: {exc}"
                continue
            rec = rep.to_dict() if hasattr(rep, "to_dict") else dict(rep)
            conv = traj.converged
            retime = traj.metadata.get("retime")
            rec.update(task=task, episode=eid, ik_converged_fraction=None if conv is None else float(conv.mean()), retime=retime)
            if retime and retime.get("retimed"):
                cell["retimed"] += 1
                cell["stretch_max"] = max(cell["stretch_max"], float(retime["stretch"]))
            episodes.append(rec)
            cell["successes"] += int(bool(rec["success"]))
            cell["trials"] += 1
            if rec.get("mode") not in cell["modes"]:
                cell["modes"].append(rec.get("mode"))
    table = list(cells.values())
    for c in table:
        ik = [e["ik_converged_fraction"] for e in episodes if e["task"] == c["task"] and e["embodiment"] == c["embodiment"]]
        c["success_rate"] = c["successes"] / c["trials"] if c["trials"] else None
        c["ik_converged_fraction_mean"] = None if not ik or None in ik else sum(ik) / len(ik)
    return {
        "simulator": args.simulator, "mode": args.mode, "retime": args.retime, "hold_rot_tol": args.hold_rot_tol,
        "embodiments": names, "table": table,
        "episodes": episodes,
    }  # fmt: skip


def print_table(doc: dict[str, Any]) -> None:
    """Task x embodiment table of ``successes/trials (mode)``, and ``retimed N, max S x`` where arms were slowed down."""
    tasks = list(dict.fromkeys(c["task"] for c in doc["table"]))
    by = {(c["task"], c["embodiment"]): c for c in doc["table"]}
    header = ["TASK", *doc["embodiments"]]
    rows = [header]
    for task in tasks:
        row = [task]
        for name in doc["embodiments"]:
            c = by.get((task, name))
            if c is None or (c.get("error") and not c["trials"]):
                row.append("unsupported" if c else "-")
            else:
                note = f" retimed {c['retimed']}, max {c['stretch_max']:.2f}x" if c.get("retimed") else ""
                row.append(f"{c['successes']}/{c['trials']} ({'+'.join(c['modes'])}){note}")
        rows.append(row)
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    for r in rows:
        print("  ".join(x.ljust(w) for x, w in zip(r, widths)).rstrip())


def cmd_replay(args: argparse.Namespace) -> int:
    """Run the table; print it (or the JSON with ``--json``) and write ``--out``."""
    doc = run_table(args)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(doc, indent=2, default=str))
    if args.json:
        json.dump(doc, sys.stdout, indent=2, default=str)
        sys.stdout.write("\n")
    else:
        print_table(doc)
        if args.out is not None:
            print(f"wrote {args.out}")
    if not doc["episodes"]:  # nothing was replayed: every embodiment failed on every demo
        errors = sorted({c["error"] for c in doc["table"] if c.get("error")})
        print(f"rwsdk replay: error: no episode was replayed ({'; '.join(errors)[:500]})", file=sys.stderr)
        return 1
    return 0
