"""``rwsdk run PIPELINE.toml``: the batch data-engine pipeline (rwsdk-export), resumable, with a summary table."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


def register(sub: Any) -> None:
    """Add the ``run`` sub-command to argparse sub-parsers ``sub``."""
    p = sub.add_parser("run", help="run a PIPELINE.toml over a folder of demos (resumable)")
    p.add_argument("pipeline", type=Path, help="the PIPELINE.toml")
    p.add_argument("--workers", "-j", type=int, default=None, help="processes (default: [run] workers of the TOML)")
    p.add_argument("--backend", choices=("local", "ray"), default="local", help="local process pool (default) or Ray tasks")
    p.add_argument("--address", default=None, help="Ray cluster address (with --backend ray; default: start a local Ray)")
    p.add_argument("--retry-failed", action="store_true", help="run again the units the manifest records as failed")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=cmd_run)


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
    w = max(len(r[0]) for r in rows)
    for k, v in rows:
        print(f"{k.ljust(w)}  {v}")
    for stage, n in s["failures_by_stage"].items():
        print(f"failures at {stage}: {n}")
    for f in s["failures"]:
        print(f"  {f['unit']} [{f['stage']}] {f['error']}")


def cmd_run(args: argparse.Namespace) -> int:
    """Run the pipeline; exit code 0 when every unit is done, 1 when some failed (they are listed)."""
    from rwsdk.errors import ValidationError

    try:
        from rwsdk_export.pipeline import load_config, run_pipeline
    except ImportError as exc:
        from rwsdk.errors import MissingDependencyError

        raise MissingDependencyError("rwsdk_export", "pipeline", "rwsdk-export") from exc
    if args.workers is not None and args.workers < 1:
        raise ValidationError("--workers", ">= 1", str(args.workers))
    if args.address is not None and args.backend != "ray":
        raise ValidationError("--address", "only with --backend ray", args.address)
    cfg = load_config(args.pipeline)
    summary = run_pipeline(
        cfg,
        workers=args.workers,
        progress=not args.no_progress,
        retry_failed=args.retry_failed,
        backend=args.backend,
        address=args.address,
    )
    if args.json:
        json.dump(summary, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print_summary(summary)
        print(f"summary: {cfg.out / 'summary.json'}")
    return 1 if summary["failed"] else 0


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry (``python -m rwsdk.cli.run PIPELINE.toml``) until ``run`` is wired into the main CLI."""
    parser = argparse.ArgumentParser(prog="rwsdk")
    register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["run", *(sys.argv[1:] if argv is None else argv)])
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())
