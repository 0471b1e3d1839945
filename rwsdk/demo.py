"""``rwsdk demo``: the main job on a bundled real capture, end to end.

The recording is one TACO take (``rwsdk/samples/taco_20231104_010``: a right hand picks up a roller, carries it
~0.22 m and puts it down; 135 frames at 30 fps; Liu et al., CVPR 2024, CC BY 4.0, package data of the core with its
LICENSE). With the first-party plugins installed the demo is ``rwsdk run`` on that take: it writes
``out/PIPELINE.toml`` and runs ``rwsdk run`` on it in a child process (the command plugin of rwsdk-export; the core
never imports a plugin), so the chain is the pipeline's own: read (``hoi_npz``) -> canonical actions (with the grasp estimator's
hold segments) -> retarget to :data:`DEFAULT_EMBODIMENTS` (seven arms, two hands; arms retimed where their
velocity limits bind) -> ``hand_mirror`` (arms), ``trajectory`` and ``object_swap`` augmentation -> physical MuJoCo
replay of every episode (an augmented episode is kept only when its replay succeeds; the original is kept and
flagged either way) -> a rendered third-person camera -> LeRobot v3 (MP4 video) and HDF5 per embodiment. The
pipeline's progress bar shows the units; the closing table has one row per embodiment: IK frames within
tolerance, the original's replay outcome, augmented episodes kept, episodes exported.

Written to ``out``: the pipeline's folders (``work/``, ``export/lerobot/<emb>/``, ``export/hdf5/<emb>.hdf5``,
``manifest.jsonl``, ``summary.json``, ``run.log`` with the run's own summary), ``demo.npz`` (the canonical take),
``<emb>/trajectory.npz`` and ``<emb>/report.json`` (the original episode's trajectory and retargeting report),
``report.json`` (everything) and ``trajectories.png``. A second ``rwsdk demo`` on the same ``out`` resumes: finished
units are not recomputed.

Exit code: 0 when at least one embodiment's episodes were exported (failed replays are reported in the table, not
in the exit code: on this take physical replay does not yet lift the roller on most arms); 1 when nothing was
exported (every unit failed, or the export failed). Without rwsdk-export, rwsdk-mujoco, rwsdk-augment or
rwsdk-readers (a plain ``pip install rwsdk``) the demo retargets what it can read (the take with rwsdk-readers,
else the synthetic pick-and-place of :mod:`rwsdk.synthetic`), says on stderr which stages it skipped and why,
and exits 0 when the retargeting worked.
"""

from __future__ import annotations

import json
import shlex
import shutil
import subprocess
import sys
from importlib import resources
from pathlib import Path
from typing import Any

from rwsdk.errors import PluginError
from rwsdk.plugins.registry import default_registry
from rwsdk.report_table import print_report_table
from rwsdk.retargeting import expand_embodiments, get_embodiment, report_for, write_json

SAMPLE_DIR = "samples/taco_20231104_010"
"""The bundled recording, a folder of package data of ``rwsdk`` (npz, the roller's mesh, LICENSE, PROVENANCE)."""
SAMPLE_FILE = "taco_20231104_010.npz"
RECORDING = "TACO take 20231104_010 (Liu et al., CVPR 2024, CC BY 4.0): a right hand picks up a roller and puts it down"
TASK = "pick up the roller, carry it and put it down"
"""The take's task sentence (the episodes' ``task``, LeRobot's ``meta/tasks.parquet``): the recording carries no
instruction, so the demo's PIPELINE.toml gives it (``[input] task``), as the take's README describes it."""
DEFAULT_EMBODIMENTS = ("all-arms", "allegro-right", "inspire-right")
"""Seven arms and two hands."""
AUGMENT: tuple[tuple[str, dict[str, Any]], ...] = (
    ("hand_mirror", {}),
    ("trajectory", {"count": 1, "seed": 0, "xy_range": 0.05, "yaw_range": 0.3}),
    ("object_swap", {"k": 1, "replay_check": False}),  # the pipeline replays every episode itself
)
"""One episode per augmenter: the demo stays within minutes on two cores."""
ESTIMATOR_OPTIONS = {"grasp_site": True}
"""The arms' grasp from the roller's mesh (robowheel_grasp's grasp site, docs/estimators/grasp.md): the hand-derived
grasp point lies 1-2 cm outside the handle and closes along its length, and no arm lifts the roller (0/7)."""
RENDER = {"cameras": ["third_person"], "width": 64, "height": 48, "mesh_cell": 0.004, "quality": "fast"}
"""The dataset camera: 64 x 48 px, drawn from a copy of the scene whose visual meshes are clustered on a 4 mm grid
(``[render] mesh_cell``, docs/data_engine.md): software OpenGL draws every one of an arm's 100k-270k visual triangles
whatever the image size (iiwa7 on the TACO take: 113 ms of CPU a frame, 36 ms with the copy; mean pixel difference
1.0-1.6 / 255 on iiwa7, kinova_gen3, ur5e and xarm7), without multisampling (``quality = "fast"``: shadows kept,
mean pixel difference 0.6-1.1 / 255, 1.7-2x less CPU per image in benchmarks/render_scale.py)."""
FORMATS = ("hdf5", "lerobot")
NEEDED = (
    ("reader", "hoi_npz", "rwsdk-readers"),
    ("command", "run", "rwsdk-export"),
    ("simulator", "mujoco", "rwsdk-mujoco"),
    *(("exporter", f, "rwsdk-export") for f in FORMATS),
    *(("augmenter", a, "rwsdk-augment") for a, _ in AUGMENT),
)
"""(kind, name, distribution) of every plugin the full chain uses."""


def sample_path() -> Path:
    """The bundled TACO take (``rwsdk/samples/taco_20231104_010/taco_20231104_010.npz``)."""
    return Path(str(resources.files("rwsdk") / SAMPLE_DIR / SAMPLE_FILE))


def missing_plugins(registry: Any = None) -> list[str]:
    """``"kind name (distribution): why"`` for each plugin of :data:`NEEDED` that is not installed (or claimed twice).

    Nothing is imported here: the pipeline runs in its own process, which must import mujoco only after
    ``rwsdk run`` has picked the OpenGL backend. A plugin that is installed but fails to load fails its units,
    which the table reports.
    """
    reg = default_registry() if registry is None else registry
    out = []
    for kind, name, dist in NEEDED:
        try:
            rec = reg.record(kind, name)
        except PluginError as exc:
            out.append(f"{kind} {name} ({dist}): {str(exc).splitlines()[0]}")
            continue
        if rec.status == "duplicate":
            out.append(f"{kind} {name} ({dist}): {rec.error}")
    return out


def can_encode_video() -> bool:
    """Whether the exporters can write MP4 (imageio-ffmpeg, the ``video`` extra of rwsdk-export) is installed."""
    import importlib.util

    return importlib.util.find_spec("imageio_ffmpeg") is not None


def pipeline_toml(out: Path, embodiments: list[str], render: bool = True) -> str:
    """The PIPELINE.toml of the demo: the bundled take, written to ``out`` (``export.out = "."``); ``render``: the
    camera whose frames become the LeRobot datasets' MP4 video. Written by tomli-w (paths and names are data)."""
    import tomli_w

    sample = sample_path()
    doc: dict[str, Any] = {
        "input": {"folder": str(sample.parent), "pattern": sample.name, "reader": "hoi_npz", "task": TASK},
        "retarget": {"embodiments": list(embodiments), "estimator_options": dict(ESTIMATOR_OPTIONS)},
        "augment": [{"name": name, **({"options": options} if options else {})} for name, options in AUGMENT],
        # keep_failed: the original episode is exported, flagged (next.success), when its replay fails
        "replay": {"simulator": "mujoco", "mode": "auto", "keep_failed": True},
        **({"render": dict(RENDER)} if render else {}),
        "export": {"formats": list(FORMATS), "out": "."},
    }
    header = "# written by rwsdk demo: the bundled TACO take through rwsdk run (docs/data_engine.md)\n"
    return header + tomli_w.dumps(doc)


def run_demo(
    out: Path,
    as_json: bool = False,
    embodiments: tuple[str, ...] = DEFAULT_EMBODIMENTS,
    workers: int = 2,
    progress: bool = True,
) -> int:
    """Run the demo into ``out``; the exit code (module docstring)."""
    out = Path(out)
    names = expand_embodiments(embodiments)
    missing = missing_plugins()
    if missing:
        return _retarget_only(out, as_json, names, missing)
    out.mkdir(parents=True, exist_ok=True)
    toml = out / "PIPELINE.toml"
    video = can_encode_video()
    if not video:
        print("rwsdk demo: no camera and no MP4: imageio-ffmpeg is missing (pip install 'rwsdk-export[video]')", file=sys.stderr)
    toml.write_text(pipeline_toml(out, names, render=video))
    # ``rwsdk run`` (the command plugin of rwsdk-export) in its own process: this one has imported mujoco (the
    # embodiments do) with its default OpenGL backend, the run picks one that renders here before it imports mujoco.
    # Its summary goes to run.log; its progress bar and errors (stderr) stay on the terminal.
    argv = [sys.executable, "-m", "rwsdk", "run", str(toml), "--workers", str(workers)]
    (out / "summary.json").unlink(missing_ok=True)  # written again at the end of a run that got to its export
    with open(out / "run.log", "w") as log:
        proc = subprocess.run([*argv, *([] if progress else ["--no-progress"])], stdout=log, check=False)
    error = None if (out / "summary.json").is_file() else f"rwsdk run exited {proc.returncode} (see above and {out / 'run.log'})"
    doc = _collect(out, names)
    doc["pipeline_error"] = error
    write_json(out / "report.json", doc)
    if as_json:
        json.dump(doc, sys.stdout, indent=2, default=str)
        sys.stdout.write("\n")
    else:
        _print(out, doc)
    if error:
        print(f"rwsdk demo: error: {error}", file=sys.stderr)
    for row in doc["embodiments"]:
        if row.get("error"):
            print(f"rwsdk demo: error: {row['embodiment']}: {row['error']}", file=sys.stderr)
    return 0 if any(row["episodes_exported"] for row in doc["embodiments"]) and not error else 1


def _collect(out: Path, names: list[str]) -> dict[str, Any]:
    """Per embodiment the closing table's row, the original episode's trajectory and report (copied to ``out/<emb>/``)."""
    from rwsdk.io.native import load_trajectory
    from rwsdk.plotting import plot_trajectories

    units = {}
    for p in sorted((out / "work").glob("*/unit.json")):
        if not p.parent.name.startswith("."):
            u = json.loads(p.read_text())
            units[u["embodiment"]] = (p.parent, u)
    summary = json.loads((out / "summary.json").read_text()) if (out / "summary.json").is_file() else {}
    failures = {f["unit"].rsplit("__", 1)[-1]: f for f in summary.get("failures", [])}
    rows, reports, trajs = [], [], {}
    for name in names:
        row: dict[str, Any] = {"embodiment": name}
        if name not in units:
            f = failures.get(name)
            row.update(error=f"[{f['stage']}] {f['error']}" if f else "not run", episodes_exported=0)
            reports.append({"embodiment": name, "error": row["error"]})
            rows.append(row)
            continue
        folder, unit = units[name]
        c = unit["counts"]
        orig = next((e for e in unit["episodes"] if e["augmentation"] == "orig"), None)
        aug = [e for e in unit["episodes"] if e["augmentation"] != "orig"]
        row.update(
            augmented=c["augmented"], augmented_kept=sum(e["success"] for e in aug), augment_rejected=c["rejected"],
            augment_skipped=c["skipped"], episodes_exported=len(unit["episodes"]),
            reasons=c.get("reasons", {}),
        )  # fmt: skip
        if orig is not None:
            base = folder / orig["episode_id"]
            traj = load_trajectory(f"{base}.traj.npz")
            rep = {"embodiment": name, **report_for(get_embodiment(name), traj)}
            (out / name).mkdir(parents=True, exist_ok=True)
            shutil.copyfile(f"{base}.traj.npz", out / name / "trajectory.npz")
            write_json(out / name / "report.json", rep)
            if not (out / "demo.npz").is_file():
                shutil.copyfile(f"{base}.demo.npz", out / "demo.npz")
            reports.append(rep)
            trajs[name] = traj
            row.update(
                frames=rep.get("frames"), frames_in_tolerance=rep.get("converged_frames"),
                replay_success=bool(orig["success"]), replay_reason=orig["report"].get("reason", ""),
                replay_mode=orig["report"].get("mode"),
            )  # fmt: skip
        rows.append(row)
    doc: dict[str, Any] = {
        "recording": {"path": str(sample_path()), "description": RECORDING, "reader": "hoi_npz"},
        "frames": _demo_frames(out),
        "embodiments": rows,
        "reports": reports,
        "pipeline": summary,
        "exports": {
            "lerobot": sorted(str(p) for p in (out / "export" / "lerobot").glob("[!.]*") if p.is_dir()),
            "hdf5": sorted(str(p) for p in (out / "export" / "hdf5").glob("*.hdf5")),
            "mp4": sorted(str(p) for p in (out / "export" / "lerobot").glob("*/videos/**/*.mp4")),
        },
    }
    arms = {k: t for k, t in trajs.items() if t.ee_poses is not None}
    if arms:
        doc["plot"] = str(plot_trajectories(arms, out / "trajectories.png"))
    return doc


def _demo_frames(out: Path) -> int | None:
    if not (out / "demo.npz").is_file():
        return None
    from rwsdk.io.native import load_demo

    return load_demo(out / "demo.npz").num_frames


def _print(out: Path, doc: dict[str, Any]) -> None:
    rec = doc["recording"]
    print(f"recording: {rec['description']} ({doc['frames']} frames)\n  {rec['path']}")
    head = ("EMBODIMENT", "IK FRAMES IN TOL", "REPLAY (original)", "AUGMENTED KEPT", "EPISODES EXPORTED")
    rows = [head]
    for r in doc["embodiments"]:
        if r.get("error"):
            rows.append((r["embodiment"], "error: " + r["error"], "", "", "0"))
            continue
        replay = "-" if "replay_success" not in r else ("ok" if r["replay_success"] else f"failed: {r['replay_reason']}")
        note = f" ({r['augment_rejected']} rejected)" if r["augment_rejected"] else ""
        rows.append((
            r["embodiment"], f"{r.get('frames_in_tolerance', '-')}/{r.get('frames', '-')}", replay,
            f"{r['augmented_kept']}/{r['augmented']}{note}", str(r["episodes_exported"]),
        ))  # fmt: skip
    widths = [max(len(row[i]) for row in rows) for i in range(len(head))]
    for row in rows:
        print("  ".join(x.ljust(w) for x, w in zip(row, widths)).rstrip())
    ex = doc["exports"]
    print(f"wrote {out}/: LeRobot v3 {len(ex['lerobot'])} datasets (export/lerobot/<emb>, {len(ex['mp4'])} MP4), "
          f"HDF5 {len(ex['hdf5'])} files (export/hdf5/<emb>.hdf5), report.json, trajectories.png, run.log")  # fmt: skip
    _print_view(out, [r["embodiment"] for r in doc["reports"] if "error" not in r])


def _print_view(out: Path, names: list[str]) -> None:
    if names:  # the rwsdk-viewer command that opens this result
        paths = [out / "demo.npz", *(out / name / "trajectory.npz" for name in names)]
        print("view it: rwsdk view " + " ".join(shlex.quote(str(p)) for p in paths))


def _retarget_only(out: Path, as_json: bool, names: list[str], missing: list[str]) -> int:
    """Without the plugins of the full chain: retarget the take (or the synthetic sample) and say what was skipped."""
    from rwsdk.canonical import canonicalize
    from rwsdk.io.native import save
    from rwsdk.plotting import plot_trajectories
    from rwsdk.retargeting import retarget_many

    reg = default_registry()
    if "hoi_npz" in reg.names("reader") and not any(m.startswith("reader hoi_npz") for m in missing):
        from rwsdk.loading import load_demo

        demo, source = load_demo(sample_path(), reader="hoi_npz"), {"path": str(sample_path()), "description": RECORDING}
    else:
        from rwsdk.synthetic import load_sample

        demo = load_sample("pick_and_place")
        source = {"path": None, "description": "synthetic pick-and-place from real hand shapes (rwsdk-readers is missing)"}
    canon, frame = canonicalize(demo)
    save(canon, out / "demo.npz")
    outcomes = retarget_many(canon, names, out)
    reports = [o.report for o in outcomes]
    skipped = "physical replay, augmentation and the LeRobot / HDF5 / MP4 export"
    doc: dict[str, Any] = {"recording": source, "frames": demo.num_frames, "canonical_frame": frame.method,
                           "reports": reports, "skipped": {"stages": skipped, "missing": missing}}  # fmt: skip
    trajs = {o.name: o.trajectory for o in outcomes if o.trajectory is not None and o.trajectory.ee_poses is not None}
    if trajs:
        doc["plot"] = str(plot_trajectories(trajs, out / "trajectories.png"))
    write_json(out / "report.json", doc)
    if as_json:
        json.dump(doc, sys.stdout, indent=2, default=str)
        sys.stdout.write("\n")
    else:
        print(f"recording: {source['description']} ({demo.num_frames} frames)")
        print_report_table(reports)
        print(f"wrote {out}/ (demo.npz, <embodiment>/trajectory.npz, report.json, trajectories.png)")
        _print_view(out, [o.name for o in outcomes if o.trajectory is not None])
    print(f"rwsdk demo: skipped {skipped}: missing " + "; ".join(missing), file=sys.stderr)
    failed = [o for o in outcomes if o.error]
    for o in failed:
        print(f"rwsdk demo: error: {o.name}: {o.error}", file=sys.stderr)
    return 1 if len(failed) == len(outcomes) else 0
