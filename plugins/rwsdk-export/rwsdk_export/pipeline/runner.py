"""Run a pipeline over a folder of demos: a local process pool, a progress bar, resumable via the work folder.

``out/work/<unit>/`` (renamed into place when complete) is the truth of what is finished: a finished unit is
never recomputed. ``out/manifest.jsonl`` logs every unit outcome; a failed unit is recorded there with its stage
and error and is not retried unless ``retry_failed``. The export stage rebuilds ``out/export/<format>`` from all
finished units on every run (each exporter writes atomically).
"""

from __future__ import annotations

import json
import multiprocessing as mp
import time
import warnings
from collections import Counter
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from rwsdk_export.pipeline import manifest
from rwsdk_export.pipeline.config import PipelineConfig
from rwsdk_export.pipeline.work import recording_name, run_unit, unit_id


def plan(cfg: PipelineConfig) -> list[tuple[Path, str]]:
    """(demo path, embodiment) per unit, sorted.

    An input is a file or a folder recording (a HOT3D capture folder, ``pattern = "P0003_*"``) matching the
    pattern; hidden entries and the output folder are left out. Raises FileFormatError when nothing matches and
    ValidationError when two inputs would share a unit id (:func:`rwsdk_export.pipeline.work.recording_name`).
    """
    from rwsdk.errors import FileFormatError, ValidationError

    out = cfg.out.resolve()
    inputs = sorted(
        p
        for p in cfg.folder.glob(cfg.pattern)
        if (p.is_file() or p.is_dir())
        and not any(part.startswith(".") for part in p.relative_to(cfg.folder).parts)
        and not (p.resolve() == out or out in p.resolve().parents or p.resolve() in out.parents)
    )
    if not inputs:
        raise FileFormatError(cfg.folder, f"no demo file or recording folder matches {cfg.pattern!r}")
    names: dict[str, list[str]] = {}
    for p in inputs:
        names.setdefault(recording_name(p, cfg.folder), []).append(str(p.relative_to(cfg.folder)))
    clash = {k: v for k, v in names.items() if len(v) > 1}
    if clash:
        raise ValidationError(
            f"{cfg.source}: input", "inputs whose paths without their suffix differ (each gets one unit id)",
            "; ".join(f"{' and '.join(v)} -> {k!r}" for k, v in clash.items()),
        )  # fmt: skip
    return [(p, e) for p in inputs for e in cfg.embodiments]


def run_pipeline(
    cfg: PipelineConfig,
    workers: int | None = None,
    progress: bool = True,
    retry_failed: bool = False,
    backend: str = "local",
    address: str | None = None,
    gl: str | None = None,
    wait: float = 0.0,
) -> dict[str, Any]:
    """Run every unit not yet finished, then export; returns the summary (also written to ``out/summary.json``).

    ``backend``: ``"local"`` (a process pool of ``workers``; inline for 1) or ``"ray"`` (Ray tasks; ``address``
    joins a running cluster, None starts a local instance with ``workers`` CPUs). ``gl``: the OpenGL backend of a
    run with ``[render]`` (``egl``, ``osmesa``, ``glfw``; None: :func:`rwsdk_export.pipeline.gl.choose_gl` picks one
    that works here). The run holds ``out/run.lock`` (:class:`rwsdk_export.pipeline.lock.RunLock`): a second run on
    the same folder waits ``wait`` seconds, then raises RunInProgressError. Staging left by a killed run (unit
    folders, export folders and files) is removed first.
    """
    from rwsdk_export.pipeline.gl import choose_gl
    from rwsdk_export.pipeline.lock import RunLock

    units = plan(cfg)
    chosen = choose_gl(gl) if (cfg.render or gl is not None) else None
    with RunLock(cfg.out, wait=wait) as lock:
        summary = _run_locked(cfg, units, workers, progress, retry_failed, backend, address)
        summary["gl"] = chosen
        summary["stale_lock"] = lock.stale
        (cfg.out / "summary.json").write_text(json.dumps(summary, indent=2))
    return summary


def _run_locked(
    cfg: PipelineConfig,
    units: list[tuple[Path, str]],
    workers: int | None,
    progress: bool,
    retry_failed: bool,
    backend: str,
    address: str | None,
) -> dict[str, Any]:
    from tqdm import tqdm

    from rwsdk.errors import ValidationError

    if backend not in ("local", "ray"):
        raise ValidationError("run_pipeline.backend", "'local' or 'ray'", repr(backend))
    if address is not None and backend != "ray":
        raise ValidationError("run_pipeline.address", "only with backend='ray'", repr(address))

    work = cfg.out / "work"
    log = cfg.out / "manifest.jsonl"
    _clean_staging(work)
    cleaned = clean_export_staging(cfg.out / "export")
    done = (
        {p.name for p in work.glob("*") if not p.name.startswith(".") and (p / "unit.json").is_file()} if work.exists() else set()
    )
    failed = {r["unit"] for r in manifest.read(log) if r.get("status") == "failed"} - done
    ids = {(p, e): unit_id(p, e, cfg.folder) for p, e in units}
    todo = [(p, e) for p, e in units if ids[p, e] not in done and (retry_failed or ids[p, e] not in failed)]
    skipped = len(units) - len(todo)
    n = workers or cfg.workers
    shared = cfg.to_dict()
    bar = tqdm(total=len(todo), desc="rwsdk run", unit="unit", disable=not progress)
    t0 = time.perf_counter()
    records = []
    ray_info = None
    warmed, warm_s = [], 0.0

    def finish(rec: dict[str, Any]) -> None:
        manifest.append(log, rec)
        records.append(rec)
        bar.update(1)
        bar.set_postfix(failed=sum(r["status"] == "failed" for r in records))

    try:
        if backend == "ray":
            from rwsdk_export.pipeline.ray_backend import run_ray

            ray_info = run_ray(todo, shared, work, finish, n, address, cfg.folder, ids)
        elif n == 1:
            for p, e in todo:
                finish(run_unit(shared, str(p), e, str(work)))
        else:
            from rwsdk_export.pipeline.prepare import prewarm

            # the demo stages of the inputs the workers start with, the imports and the objects' convex pieces, made
            # here once and inherited by every forked worker (each made its own copy: 2 V-HACD runs per worker)
            warm_t = time.perf_counter()
            warmed = prewarm(shared, todo, n)
            warm_s = time.perf_counter() - warm_t
            with ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("fork")) as pool:
                futs = [pool.submit(run_unit, shared, str(p), e, str(work)) for p, e in todo]
                for f in as_completed(futs):
                    finish(f.result())
    finally:
        bar.close()
    t1 = time.perf_counter()
    exported = export_all(cfg)
    summary = summarize(cfg, units, records, skipped, exported)
    summary["staging_cleaned"] = cleaned
    summary["timing"] = {
        "prewarm_wall_s": round(warm_s, 3), "prewarmed": warmed, "units_wall_s": round(t1 - t0, 3),
        "export_wall_s": round(time.perf_counter() - t1, 3),
    }  # fmt: skip
    if ray_info is not None:  # units per node, tasks, batch size, the units re-submitted after a lost node
        summary["ray"] = ray_info
        summary["retried"] = sorted({r["unit"] for r in ray_info["retried"]})
    return summary


def _clean_staging(work: Path) -> None:
    """Remove the staging directories (``.<unit>.*``) a killed run left behind; they never count as finished."""
    import shutil

    for p in work.glob(".*") if work.exists() else ():
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)


def clean_export_staging(export: Path) -> list[str]:
    """Remove what an interrupted export left under ``export/`` (hidden entries there and one level down: the npz
    and LeRobot staging folders ``.npz.*``, ``lerobot/.panda.*``, the HDF5 temp files ``.*.hdf5.tmp*``, an old copy
    ``.*.old``); only called under the run lock, so no other run is writing them. Returns the removed paths."""
    import shutil

    gone = []
    for p in sorted([*export.glob(".*"), *export.glob("*/.*")]) if export.is_dir() else ():
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)
        gone.append(str(p.relative_to(export)))
    return gone


def load_episodes(cfg: PipelineConfig) -> list[Any]:
    """Every kept episode of every finished unit, as :class:`rwsdk_export.Episode`, in unit order."""
    import numpy as np

    from rwsdk.io.native import load_demo, load_trajectory
    from rwsdk_export.episode import Episode

    eps = []
    for d in sorted((cfg.out / "work").glob("*/unit.json")):
        if d.parent.name.startswith("."):
            continue  # a staging directory of a killed run
        unit = json.loads(d.read_text())
        for e in unit["episodes"]:
            base = d.parent / e["episode_id"]
            frames = {}
            if Path(f"{base}.frames.npz").exists():
                with np.load(f"{base}.frames.npz") as z:
                    frames = {k: z[k] for k in z.files}
            state = {}
            if Path(f"{base}.state.npz").exists():  # the replay's simulated state (rwsdk_export.replay_state)
                with np.load(f"{base}.state.npz") as z:
                    state = {k: z[k] for k in z.files}
            eps.append(
                Episode(
                    e["episode_id"],
                    load_demo(f"{base}.demo.npz"),
                    load_trajectory(f"{base}.traj.npz"),
                    e["report"],
                    frames,
                    metadata={"unit": unit["unit"], "augmentation": e["augmentation"], "demo_file": unit["demo"]},
                    replay_state=state,
                )
            )
    return eps


def export_all(cfg: PipelineConfig) -> dict[str, int]:
    """Export every kept episode in each format; episodes per format.

    LeRobot: one dataset per embodiment (``export/lerobot/<embodiment>``); HDF5: one file per embodiment
    (``export/hdf5/<embodiment>.hdf5``: robomimic batches one action width); npz: one folder (``export/npz``).
    """
    from rwsdk.plugins.registry import get_plugin

    eps = load_episodes(cfg)
    if not eps:
        warnings.warn(f"no finished episode under {cfg.out / 'work'}: nothing exported", UserWarning, stacklevel=2)
        return {}
    out = cfg.out / "export"
    counts = {}
    for fmt in cfg.formats:
        exp = get_plugin("exporter", fmt)
        opts = cfg.export_options.get(fmt, {})
        if fmt in ("lerobot", "hdf5"):
            for emb in dict.fromkeys(ep.trajectory.embodiment for ep in eps):
                dest = out / fmt / (f"{emb}.hdf5" if fmt == "hdf5" else emb)
                exp.export([ep for ep in eps if ep.trajectory.embodiment == emb], dest, overwrite=True, **opts)
        else:
            exp.export(eps, out / fmt, overwrite=True, **opts)
        counts[fmt] = len(eps)
    return counts


def summarize(
    cfg: PipelineConfig, units: list, records: list[dict[str, Any]], skipped: int, exported: dict[str, int]
) -> dict[str, Any]:
    """Counts per stage and failures by reason over the whole run history.

    Finished units are read from their ``unit.json`` (the truth, even when a kill -9 lost the manifest line);
    failures from the manifest.
    """
    work = cfg.out / "work"
    done = [json.loads(p.read_text()) for p in sorted(work.glob("*/unit.json")) if not p.parent.name.startswith(".")]
    names = {d["unit"] for d in done}
    hist = {r["unit"]: r for r in manifest.read(cfg.out / "manifest.jsonl")}
    failed = [r for r in hist.values() if r["status"] == "failed" and r["unit"] not in names]
    c: Counter[str] = Counter()
    for r in done:
        for k in ("augmented", "rejected", "skipped", "replay_failed", "kept", "retimed"):
            c[k] += r["counts"].get(k, 0)
    summary = {
        "units": len(units),
        "ran_now": len(records),
        "skipped_finished_or_failed": skipped,
        "done": len(done),
        "failed": len(failed),
        "augmented": c["augmented"],
        "augment_rejected": c["rejected"],
        "augment_skipped": c["skipped"],
        "replay_failed": c["replay_failed"],
        "episodes_kept": c["kept"],
        "episodes_retimed": c["retimed"],
        "exported": exported,
        "failures_by_stage": dict(Counter(r["stage"] for r in failed)),
        "failures": [{"unit": r["unit"], "stage": r["stage"], "error": f"{r['error_type']}: {r['error']}"} for r in failed],
    }
    (cfg.out / "summary.json").write_text(json.dumps(summary, indent=2))
    return summary
