"""``rwsdk models``: where each robot model wheel comes from, and ``rwsdk models fetch`` for the fetched ones.

``rwsdk models`` lists the model wheels rwsdk knows how to provide: the ``rwsdk[models]`` extra (installed by pip
with their dependencies) and the fetched wheels of :mod:`rwsdk.embodiments.model_cache` (robosuite,
gymnasium-robotics), each with its state: ``installed`` (in this environment), ``fetched`` (in the cache) or
``missing`` with the command that provides it. ``rwsdk models fetch [NAME ...]`` fetches the named wheels (default:
every fetched wheel that is not installed).
"""

from __future__ import annotations

import argparse
import json
import sys
from importlib import metadata
from typing import Any


def model_wheels() -> list[dict[str, Any]]:
    """One record per known model wheel: name, how it is provided, state, version, root directory, hint."""
    from rwsdk.embodiments.model_cache import FETCHED
    from rwsdk.embodiments.model_source import distribution, install_hint, models_extra
    from rwsdk.errors import MissingDependencyError

    rows = []
    for name in sorted(models_extra() | set(FETCHED)):
        row: dict[str, Any] = {"name": name, "provided_by": "rwsdk models fetch" if name in FETCHED else "rwsdk[models]"}
        try:
            dist = distribution(name)
        except MissingDependencyError:
            row.update(state="missing", version=None, root=None, hint=install_hint(name))
        else:
            try:
                metadata.distribution(name)
                state = "installed"
            except metadata.PackageNotFoundError:
                state = "fetched"
            row.update(state=state, version=dist.version, root=str(dist.locate_file("")), hint=None)
        rows.append(row)
    return rows


def cmd_models(args: argparse.Namespace) -> int:
    rows = model_wheels()
    if args.json:
        json.dump({"wheels": rows}, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    for r in rows:
        where = r["root"] if r["root"] else r["hint"]
        print(f"{r['name']:<20} {r['state']:<9} {r['version'] or '-':<8} {where}")
    return 0


def cmd_fetch(args: argparse.Namespace) -> int:
    from rwsdk.embodiments.model_cache import FETCHED, fetch

    names = args.names or sorted(FETCHED)
    for name in names:
        try:
            dist = metadata.distribution(name)
        except metadata.PackageNotFoundError:
            print(f"{name}: {fetch(name)}")
        else:
            print(f"{name}: installed in this environment ({dist.version}), not fetched")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``rwsdk models`` (with its ``fetch`` sub-command) to ``sub``."""
    p = sub.add_parser("models", help="list the robot model wheels and where they come from; fetch robosuite etc.")
    p.add_argument("--json", action="store_true", help="one JSON document on stdout")
    p.set_defaults(func=cmd_models)
    msub = p.add_subparsers(dest="models_command", metavar="SUBCOMMAND")
    f = msub.add_parser("fetch", help="unpack the pinned model wheels whose dependencies rwsdk cannot install")
    f.add_argument("names", nargs="*", metavar="NAME", help="wheels to fetch (default: all of them)")
    f.set_defaults(func=cmd_fetch)
