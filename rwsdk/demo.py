"""``rwsdk demo``: the main job on the bundled sample, end to end.

The bundled sample is a pick-and-place demo built from real hand shapes (the 621-frame MediaPipe
recording) by :mod:`rwsdk.synthetic` and labelled synthetic. The demo canonicalizes it,
retargets it to every installed arm, prints the report table, and writes to ``out``: the demo
(``demo.npz``), per arm ``<arm>/trajectory.npz`` and ``<arm>/report.json``, ``report.json``
with all reports, and ``trajectories.png`` (TCP path and gripper state over time per arm).
"""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path

from rwsdk.canonical import canonicalize
from rwsdk.io.native import save
from rwsdk.plotting import plot_trajectories
from rwsdk.report_table import print_report_table
from rwsdk.retargeting import expand_embodiments, retarget_many, write_json
from rwsdk.synthetic import load_sample


def run_demo(out: Path, as_json: bool = False, embodiments: tuple[str, ...] = ("all-arms",)) -> int:
    out = Path(out)
    demo = load_sample("pick_and_place")
    canon, frame = canonicalize(demo)
    save(canon, out / "demo.npz")
    names = expand_embodiments(embodiments)
    outcomes = retarget_many(canon, names, out)
    reports = [o.report for o in outcomes]
    doc = {
        "sample": demo.provenance.get("generator", "pick_and_place"),
        "frames": demo.num_frames,
        "canonical_frame": frame.method,
        "reports": reports,
    }
    trajs = {o.name: o.trajectory for o in outcomes if o.trajectory is not None}
    if trajs:
        doc["plot"] = str(plot_trajectories(trajs, out / "trajectories.png"))
    write_json(out / "report.json", doc)
    if as_json:
        json.dump(doc, sys.stdout, indent=2, default=str)
        sys.stdout.write("\n")
    else:
        print(f"sample: {doc['sample']} ({demo.num_frames} frames, synthetic pick-and-place from real hand shapes)")
        print_report_table(reports)
        print(f"wrote {out}/ (demo.npz, <arm>/trajectory.npz, report.json, trajectories.png)")
        if trajs:  # the rwsdk-viewer command that opens this result
            paths = [out / "demo.npz", *(out / name / "trajectory.npz" for name in trajs)]
            print("view it: rwsdk view " + " ".join(shlex.quote(str(p)) for p in paths))
    failed = [o for o in outcomes if o.error]
    for o in failed:
        print(f"rwsdk demo: error: {o.name}: {o.error}", file=sys.stderr)
    return 1 if failed else 0
