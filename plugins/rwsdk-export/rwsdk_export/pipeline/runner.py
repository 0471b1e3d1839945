"""Run a pipeline over a folder of demos: a local process pool, a progress bar, resumable via the work folder.

``out/work/<unit>/`` (renamed into place when complete) is the truth of what is finished: a finished unit is
never recomputed. ``out/manifest.jsonl`` logs every unit outcome; a failed unit is recorded there with its stage
and error and is not retried unless ``retry_failed``. The export stage rebuilds ``out/export/<format>`` from all
finished units on every run (each exporter writes atomically).
"""

from __future__ import annotations

import json
import multiprocessing as mp
import warnings
from collections import Counter
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from rwsdk_export.pipeline import manifest
from rwsdk_export.pipeline.config import PipelineConfig
from rwsdk_export.pipeline.work import run_unit, unit_id


def plan(cfg: PipelineConfig) -> list[tuple[Path, str]]:
    """(demo path, embodiment) per unit, sorted; FileFormatError when the folder has no matching file."""
    from rwsdk.errors import FileFormatError

    files = sorted(p for p in cfg.folder.glob(cfg.pattern) if p.is_file())
    if not files:
        raise FileFormatError(cfg.folder, f"no demo matches {cfg.pattern!r}")
    return [(p, e) for p in files for e in cfg.embodiments]


def run_pipeline(
    cfg: PipelineConfig,
    workers: int | None = None,
    progress: bool = True,
    retry_failed: bool = False,
    backend: str = "local",
    address: str | None = None,
) -> dict[str, Any]:
    """Run every unit not yet finished, then export; returns the summary (also written to ``out/summary.json``).

    ``backend``: ``"local"`` (a process pool of ``workers``; inline for 1) or ``"ray"`` (Ray tasks; ``address``
    joins a running cluster, None starts a local instance with ``workers`` CPUs).
    """
    from tqdm import tqdm

    from rwsdk.errors import ValidationError

    if backend not in ("local", "ray"):
        raise ValidationError("run_pipeline.backend", "'local' or 'ray'", repr(backend))
    if address is not None and backend != "ray":
        raise ValidationError("run_pipeline.address", "only with backend='ray'", repr(address))

    work = cfg.out / "work"
    log = cfg.out / "manifest.jsonl"
    units = plan(cfg)
    _clean_staging(work)
    done = (
        {p.name for p in work.glob("*") if not p.name.startswith(".") and (p / "unit.json").is_file()} if work.exists() else set()
    )
    failed = {r["unit"] for r in manifest.read(log) if r.get("status") == "failed"} - done
    todo = [(p, e) for p, e in units if unit_id(p, e) not in done and (retry_failed or unit_id(p, e) not in failed)]
    skipped = len(units) - len(todo)
    n = workers or cfg.workers
    shared = cfg.to_dict()
    bar = tqdm(total=len(todo), desc="rwsdk run", unit="unit", disable=not progress)
    records = []

    def finish(rec: dict[str, Any]) -> None:
        manifest.append(log, rec)
        records.append(rec)
        bar.update(1)
        bar.set_postfix(failed=sum(r["status"] == "failed" for r in records))

    try:
        if backend == "ray":
            from rwsdk_export.pipeline.ray_backend import run_ray

            run_ray(todo, shared, work, finish, n, address)
        elif n == 1:
            for p, e in todo:
                finish(run_unit(shared, str(p), e, str(work)))
        else:
            with ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("fork")) as pool:
                futs = [pool.submit(run_unit, shared, str(p), e, str(work)) for p, e in todo]
                for f in as_completed(futs):
                    finish(f.result())
    finally:
        bar.close()
    exported = export_all(cfg)
    return summarize(cfg, units, records, skipped, exported)


def _clean_staging(work: Path) -> None:
    """Remove the staging directories (``.<unit>.*``) a killed run left behind; they never count as finished."""
    import shutil

    for p in work.glob(".*") if work.exists() else ():
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)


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
            eps.append(
                Episode(
                    e["episode_id"],
                    load_demo(f"{base}.demo.npz"),
                    load_trajectory(f"{base}.traj.npz"),
                    e["report"],
                    frames,
                    metadata={"unit": unit["unit"], "augmentation": e["augmentation"], "demo_file": unit["demo"]},
                )
            )
    return eps


def export_all(cfg: PipelineConfig) -> dict[str, int]:
    """Export every kept episode in each format (LeRobot: one dataset per embodiment); episodes per format."""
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
        if fmt == "lerobot":
            for emb in dict.fromkeys(ep.trajectory.embodiment for ep in eps):
                exp.export([ep for ep in eps if ep.trajectory.embodiment == emb], out / fmt / emb, overwrite=True, **opts)
        else:
            exp.export(eps, out / (f"{fmt}.hdf5" if fmt == "hdf5" else fmt), overwrite=True, **opts)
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
