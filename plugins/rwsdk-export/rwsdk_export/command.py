"""``rwsdk run PIPELINE.toml``: the batch data-engine pipeline, resumable, with a summary table.

A command plugin (entry point ``run`` in group ``rwsdk.commands``): the core CLI reaches it through the registry.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from pathlib import Path
from typing import Any

from rwsdk.errors import MissingDependencyError, ValidationError


def print_summary(s: dict[str, Any]) -> None:
    """The stage counts, then the failures with their reasons."""
    rows = [
        ("units", s["units"]),
        ("ran now", s["ran_now"]),
        ("skipped (finished / failed before)", s["skipped_finished_or_failed"]),
        ("done", s["done"]),
        ("failed", s["failed"]),
        ("augmented", s["augmented"]),
        ("augment rejected", s["augment_rejected"]),
        ("replay failed (dropped)", s["replay_failed"]),
        ("episodes kept", s["episodes_kept"]),
        ("episodes retimed (velocity limits)", s.get("episodes_retimed", 0)),
    ]
    rows += [(f"exported {k}", v) for k, v in s["exported"].items()]
    if s.get("gl"):
        rows.append(("OpenGL backend", s["gl"]))
    if s.get("staging_cleaned"):
        rows.append(("staging of an interrupted run removed", len(s["staging_cleaned"])))
    if s.get("ray"):
        rows.append(("ray tasks (units per task)", f"{s['ray']['tasks']} ({s['ray'].get('batch')})"))
        rows.append(("ray nodes (units each)", ", ".join(f"{k}: {v}" for k, v in s["ray"]["nodes"].items())))
        rows.append(("retried (node or worker lost)", len(s.get("retried", []))))
    if s.get("stale_lock"):
        rows.append(("stale lock taken over (pid)", s["stale_lock"].get("pid")))
    w = max(len(r[0]) for r in rows)
    for k, v in rows:
        print(f"{k.ljust(w)}  {v}")
    for stage, n in s["failures_by_stage"].items():
        print(f"failures at {stage}: {n}")
    for f in s["failures"]:
        print(f"  {f['unit']} [{f['stage']}] {f['error']}")
    for r in s.get("ray", {}).get("retried", []):
        print(f"retried {r['unit']} (attempt {r['attempt']}): {r['error']}")


def _asks_for_frames(path: Path) -> bool:
    """Whether the pipeline file has a ``[render]`` section (False where it cannot be read as a small regular TOML
    file: :func:`rwsdk_export.pipeline.load_config` then reports why)."""
    import tomllib

    try:
        if not path.is_file() or path.stat().st_size > 1 << 20:
            return False
        return "render" in tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
        return False


class RunCommand:
    """``rwsdk run``: run a PIPELINE.toml over a folder of demos; exit 0 when every unit is done, 1 when some failed."""

    name = "run"
    help = "run a PIPELINE.toml over a folder of demos (resumable)"

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        """The ``run`` arguments."""
        p.add_argument("pipeline", type=Path, help="the PIPELINE.toml")
        p.add_argument("--workers", "-j", type=int, default=None, help="processes (default: [run] workers of the TOML)")
        p.add_argument("--backend", choices=("local", "ray"), default="local", help="local process pool (default) or Ray tasks")
        p.add_argument("--address", default=None, help="Ray cluster address (with --backend ray; default: start a local Ray)")
        p.add_argument("--retry-failed", action="store_true", help="run again the units the manifest records as failed")
        p.add_argument("--gl", choices=("egl", "osmesa", "glfw"), default=None,
                       help="OpenGL backend for [render] (default: first working of GLFW if a display, EGL, OSMesa)")  # fmt: skip
        p.add_argument("--wait", type=float, default=0.0, metavar="SECONDS",
                       help="wait this long for another run on this output folder (default: refuse at once)")  # fmt: skip
        p.add_argument("--no-progress", action="store_true", help="no progress bar")
        p.add_argument("--json", action="store_true", help="print the summary as JSON")

    def run(self, args: argparse.Namespace) -> int:
        """Run the pipeline and print its summary (or the JSON with ``--json``); failed units are listed."""
        try:  # the pipeline's imports wait for the command: ``rwsdk --help`` stays light
            from rwsdk_export.pipeline import load_config, run_pipeline
        except ImportError as exc:
            raise MissingDependencyError(str(exc.name or "rwsdk_export"), "pipeline", "rwsdk-export") from exc

        if args.workers is not None and args.workers < 1:
            raise ValidationError("--workers", ">= 1", str(args.workers))
        if args.address is not None and args.backend != "ray":
            raise ValidationError("--address", "only with --backend ray", args.address)
        if args.wait < 0:
            raise ValidationError("--wait", "seconds >= 0", str(args.wait))
        if args.gl is not None or _asks_for_frames(Path(args.pipeline)):
            from rwsdk_export.pipeline.gl import choose_gl

            choose_gl(args.gl)  # before load_config: expanding a group such as "all-arms" imports mujoco
        cfg = load_config(args.pipeline)
        # with --json stdout is the summary alone: what libraries print meanwhile (Ray's "(raylet) node ... dead"
        # lines, from a thread) goes to stderr
        with contextlib.redirect_stdout(sys.stderr) if args.json else contextlib.nullcontext():
            summary = run_pipeline(
                cfg,
                workers=args.workers,
                progress=not args.no_progress,
                retry_failed=args.retry_failed,
                backend=args.backend,
                address=args.address,
                gl=args.gl,
                wait=args.wait,
            )
        if args.json:
            json.dump(summary, sys.stdout, indent=2)
            sys.stdout.write("\n")
        else:
            print_summary(summary)
            print(f"summary: {cfg.out / 'summary.json'}")
        return 1 if summary["failed"] else 0
