"""How long ``rwsdk demo`` takes, and where the time goes.

Runs ``rwsdk demo`` (the bundled TACO take through ``rwsdk run``: seven arms and two hands by default) in a child
process into a fresh folder and reports:

* wall time, and the CPU time of the demo and every process it started (user + sys, ``RUSAGE_CHILDREN``); on a
  shared machine wall time follows the load, CPU time much less, so ``cpu / cores`` is the wall time the same work
  would take on that many free cores;
* per stage (read, canonicalize, augment, retarget, replay, render, save) the wall and CPU seconds summed over the
  units (each unit records its own in ``work/<unit>/unit.json``, ``timing``), and the run's parent-side prewarm and
  export (``summary.json``, ``timing``);
* the load average before and after (``os.getloadavg``).

``--reference FILE`` takes the JSON this script wrote for another run (e.g. the code before a change, measured on
the same machine) and prints the ratios. Usage::

    python benchmarks/demo_time.py [--out DIR] [-e NAME ...] [-j N] [--json-out FILE] [--reference FILE]

Measured numbers are in docs/data_engine.md ("rwsdk demo", "Where the time goes").
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

STAGES = ("read", "canonicalize", "resolve_penetration", "augment", "retarget", "replay", "render", "save")


def stage_times(out: Path) -> dict[str, dict[str, float]]:
    """Stage -> {wall_s, cpu_s} summed over the finished units of ``out/work``; plus ``units`` (their count)."""
    total: dict[str, dict[str, float]] = defaultdict(lambda: {"wall_s": 0.0, "cpu_s": 0.0})
    units = 0
    for p in sorted((out / "work").glob("*/unit.json")):
        if p.parent.name.startswith("."):
            continue
        units += 1
        for stage, t in json.loads(p.read_text()).get("timing", {}).items():
            total[stage]["wall_s"] += t["wall_s"]
            total[stage]["cpu_s"] += t["cpu_s"]
    return {"units": {"count": units}, **{k: dict(v) for k, v in total.items()}}


def run(out: Path, embodiments: list[str], workers: int) -> dict:
    """One ``rwsdk demo`` into ``out`` (emptied first); the measurements (module doc)."""
    shutil.rmtree(out, ignore_errors=True)
    argv = [sys.executable, "-m", "rwsdk", "demo", "--out", str(out), "-j", str(workers), "--no-progress", "--json"]
    for e in embodiments:
        argv += ["-e", e]
    load0 = os.getloadavg()
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(argv, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    doc = json.loads(proc.stdout) if proc.returncode in (0, 1) and proc.stdout.strip().startswith("{") else {}
    summary = doc.get("pipeline", {})
    return {
        "argv": argv[1:],
        "returncode": proc.returncode,
        "wall_s": round(wall, 1),
        "cpu_s": round(cpu, 1),
        "cpu_over_2_cores_s": round(cpu / 2, 1),
        "load_before": [round(x, 2) for x in load0],
        "load_after": [round(x, 2) for x in os.getloadavg()],
        "stages": stage_times(out),
        "pipeline_timing": summary.get("timing", {}),
        "episodes_kept": summary.get("episodes_kept"),
        "rows": [
            {
                k: r.get(k)
                for k in (
                    "embodiment",
                    "frames_in_tolerance",
                    "frames",
                    "replay_success",
                    "augmented_kept",
                    "augmented",
                    "episodes_exported",
                )
            }
            for r in doc.get("embodiments", [])
        ],
        "stderr_tail": proc.stderr[-2000:] if proc.returncode not in (0, 1) else "",
    }


def show(res: dict, ref: dict | None = None) -> None:
    def ratio(a: float, b: float | None) -> str:
        return f"  ({b / a:.2f}x faster)" if b and a > 0 else ""

    r = ref or {}
    print(f"rwsdk demo {' '.join(res['argv'][4:])}: exit {res['returncode']}, load {res['load_before']} -> {res['load_after']}")
    print(f"  wall {res['wall_s']:.1f} s{ratio(res['wall_s'], r.get('wall_s'))}")
    print(
        f"  CPU  {res['cpu_s']:.1f} s{ratio(res['cpu_s'], r.get('cpu_s'))}  = {res['cpu_over_2_cores_s']:.1f} s on 2 free cores"
    )
    print(f"  {'stage':<20}{'wall [s]':>10}{'CPU [s]':>10}")
    for stage in STAGES:
        t = res["stages"].get(stage)
        if t:
            rt = (r.get("stages") or {}).get(stage, {})
            print(f"  {stage:<20}{t['wall_s']:>10.1f}{t['cpu_s']:>10.1f}{ratio(t['cpu_s'], rt.get('cpu_s'))}")
    for k, v in res["pipeline_timing"].items():
        if k.endswith("_s"):
            print(f"  {k:<20}{v:>10.1f}")
    for row in res["rows"]:
        print("   ", row)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="output folder (default: a temporary one)")
    ap.add_argument("-e", "--embodiment", action="append", default=[], help="subset (default: the demo's own)")
    ap.add_argument("-j", "--workers", type=int, default=2)
    ap.add_argument("--json-out", type=Path, default=None, help="write the measurements here")
    ap.add_argument("--reference", type=Path, default=None, help="a --json-out of another run to compare with")
    args = ap.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="rwsdk-demo-time-"))
    res = run(out, args.embodiment, args.workers)
    show(res, json.loads(args.reference.read_text()) if args.reference else None)
    if args.json_out:
        args.json_out.write_text(json.dumps(res, indent=2))
    return 0 if res["returncode"] == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
