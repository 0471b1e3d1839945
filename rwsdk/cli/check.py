"""``rwsdk check NAME``: run the conformance suite on installed plugins and print a table (or JSON)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


def _registry(paths: list[Path]) -> Any:
    from rwsdk.plugins.registry import Registry, default_registry

    if not paths:
        return default_registry()
    for p in reversed(paths):
        if str(p) not in sys.path:
            sys.path.insert(0, str(p))
    return Registry(paths=[str(p) for p in paths] + sys.path)


def _targets(args: argparse.Namespace, registry: Any) -> list[tuple[str, str | None]]:
    from rwsdk.errors import ValidationError
    from rwsdk.plugins.protocols import KINDS

    if args.all:
        kinds = [args.kind] if args.kind else list(KINDS)
        return [(n, k) for k in kinds for n in registry.names(k)]
    if not args.names:
        raise ValidationError("rwsdk check", "one or more plugin NAMEs, or --all", "nothing")
    return [(n, args.kind) for n in args.names]


def cmd_check(args: argparse.Namespace) -> int:
    """Run the checks; exit 0 when every plugin conforms, 1 otherwise (a plugin that fails to load counts as failing)."""
    from rwsdk.conformance import run_checks
    from rwsdk.errors import PluginError

    registry = _registry(list(args.path or []))
    reports, broken = [], []
    for name, kind in _targets(args, registry):
        try:
            reports.append(
                run_checks(
                    name,
                    kind,
                    registry=registry,
                    select=args.select,
                    samples=[str(s) for s in args.sample or []],
                    seed=args.seed,
                    samples_n=args.samples_n,
                    enforce_budget=args.enforce_budget,
                )
            )
        except PluginError as exc:  # not found, duplicate, broken: reported like a failed check
            broken.append({"plugin": name, "kind": kind, "ok": False, "error": str(exc)})
    ok = all(r.ok for r in reports) and not broken
    if args.json:
        doc = {"ok": ok, "reports": [r.to_dict() for r in reports] + broken}
        json.dump(doc, sys.stdout, indent=2, default=str)
        sys.stdout.write("\n")
    else:
        for r in reports:
            print(r.table())
            print()
        for b in broken:
            print(f"{b['plugin']}: cannot be checked: {b['error']}")
    return 0 if ok else 1


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``rwsdk check`` to the sub-command parsers."""
    from rwsdk.plugins.protocols import KINDS

    p = sub.add_parser("check", help="run the conformance suite on plugins (exit 1 on failure)")
    p.add_argument("names", nargs="*", metavar="NAME", help="plugin names (entry-point names)")
    p.add_argument("--all", action="store_true", help="every installed plugin (of --kind)")
    p.add_argument("--kind", choices=KINDS, help="plugin kind (default: found from the name)")
    p.add_argument("--json", action="store_true", help="one JSON document on stdout")
    p.add_argument("--sample", action="append", type=Path, metavar="PATH", help="a sample input for readers (repeatable)")
    p.add_argument("--select", action="append", metavar="ID", help="only checks with this id or id prefix (repeatable)")
    p.add_argument("--seed", type=int, default=0, help="base seed of the random samples (default 0)")
    p.add_argument("--samples-n", type=int, default=40, help="random poses / configurations per sampling check (default 40)")
    p.add_argument("--enforce-budget", action="store_true", help="fail common.performance when over the performance budget")
    p.add_argument("--path", action="append", type=Path, metavar="DIR", help="also look for plugin distributions in DIR")
    p.set_defaults(func=cmd_check)
