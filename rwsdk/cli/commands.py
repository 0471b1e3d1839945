"""Sub-commands. Each ``cmd_*`` takes parsed args and returns an exit code."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from rwsdk.report_table import print_report_table


def _emit_json(doc: Any) -> None:
    json.dump(doc, sys.stdout, indent=2, default=str)
    sys.stdout.write("\n")


def cmd_plugins(args: argparse.Namespace) -> int:
    from rwsdk.plugins.registry import list_plugins

    records = list_plugins(args.kind)
    if args.tag:
        records = [r for r in records if args.tag in r.tags]
    if args.json:
        _emit_json({"plugins": [r.to_dict() for r in records]})
        return 0
    rows = [(r.name, r.kind, r.distribution or "-", r.version or "-", r.status, r.error or "") for r in records]
    header = ("NAME", "KIND", "DISTRIBUTION", "VERSION", "STATUS", "ERROR")
    widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]
    for row in (header, *rows):
        print("  ".join(str(x).ljust(w) for x, w in zip(row, widths)).rstrip())
    return 0


def cmd_inspect(args: argparse.Namespace) -> int:
    from rwsdk.inspect import summarize
    from rwsdk.loading import load_demo

    demo = load_demo(args.path, reader=args.reader)
    info = summarize(demo)
    if args.json:
        _emit_json(info)
        return 0
    print(f"{args.path}: {info['frames']} frames, {info['fps']:.2f} fps, {info['duration_s']:.3f} s, frame={info['frame']}")
    print(f"  reader: {info['provenance'].get('reader')}")
    for h in info["hands"]:
        print(f"  hand {h['side']}: {h['valid_frames']}/{info['frames']} valid frames")
    for o in info["objects"]:
        print(f"  object {o['name']}: {o['valid_frames']}/{info['frames']} valid frames, mesh={'yes' if o['mesh'] else 'no'}")
    if info["body"]:
        print(f"  body: {info['body']['joints']} joints ({info['body']['skeleton']})")
    return 0


def cmd_canonicalize(args: argparse.Namespace) -> int:
    from rwsdk.canonical import canonicalize
    from rwsdk.io.native import save
    from rwsdk.loading import load_demo

    demo = load_demo(args.path, reader=args.reader)
    canon, frame = canonicalize(demo)
    out = save(canon, args.out)
    doc = {"out": str(out), "canonical_frame": frame.to_dict(), "frames": canon.num_frames}
    if args.json:
        _emit_json(doc)
    else:
        print(f"wrote {out} ({canon.num_frames} frames, canonical frame by {frame.method!r})")
    return 0


def cmd_retarget(args: argparse.Namespace) -> int:
    from rwsdk.loading import load_demo
    from rwsdk.retargeting import expand_embodiments, retarget_many, write_json

    demo = load_demo(args.path, reader=args.reader)
    names = expand_embodiments(args.embodiment)
    options = {"hand": args.hand, "ik_backend": args.ik_backend}
    if args.resolve_penetration:
        options["resolve_penetration"] = True
    if args.retime:
        options["retime"] = True
    outcomes = retarget_many(demo, names, args.out, **options)
    reports = [o.report for o in outcomes]
    doc = reports[0] if len(reports) == 1 else {"reports": reports}
    if args.out is not None:
        write_json(args.out / "report.json", doc)
    if args.json:
        _emit_json(doc)
    else:
        print_report_table(reports)
    failed = [o for o in outcomes if o.error]
    for o in failed:
        print(f"rwsdk retarget: error: {o.name}: {o.error}", file=sys.stderr)
    return 1 if failed else 0


def _parse_options(pairs: list[str]) -> dict[str, Any]:
    """``KEY=VALUE`` pairs; a VALUE that parses as JSON is used as such, else kept as a string."""
    from rwsdk.errors import ValidationError

    options: dict[str, Any] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise ValidationError("--option", "KEY=VALUE", repr(pair))
        try:
            options[key] = json.loads(value)
        except ValueError:
            options[key] = value
    return options


def video_estimators() -> list[str]:
    """Installed estimators that declare ``inputs`` containing ``"video"``."""
    from rwsdk.errors import PluginLoadError
    from rwsdk.plugins.registry import default_registry

    reg = default_registry()
    names = []
    for name in reg.names("estimator"):
        try:
            if "video" in getattr(reg.get("estimator", name), "inputs", ()):
                names.append(name)
        except PluginLoadError:
            continue
    return names


def cmd_estimate(args: argparse.Namespace) -> int:
    from rwsdk.errors import FileFormatError, ValidationError
    from rwsdk.inspect import summarize
    from rwsdk.io.native import save
    from rwsdk.plugins.registry import get_plugin

    if not args.video.is_file():
        raise FileFormatError(args.video, "no such file")
    name = args.estimator
    if name is None:
        found = video_estimators()
        if len(found) != 1:
            raise ValidationError("--estimator", "one installed video estimator (or name one)", f"{found or 'none installed'}")
        name = found[0]
    estimator = get_plugin("estimator", name)
    if "video" not in getattr(estimator, "inputs", ()):
        raise ValidationError(
            "--estimator",
            "an estimator whose inputs include 'video'",
            f"{name!r} takes {getattr(estimator, 'inputs', ('demo',))}",
        )
    demo = estimator.estimate(args.video, **_parse_options(args.option))
    out = save(demo, args.out)
    info = summarize(demo)
    if args.json:
        _emit_json({"out": str(out), "estimator": name, **info})
    else:
        hands = ", ".join(f"{h['side']} {h['valid_frames']}/{info['frames']}" for h in info["hands"]) or "no hands"
        print(f"wrote {out}: {info['frames']} frames, hands detected: {hands} (estimator {name})")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    from rwsdk.demo import DEFAULT_EMBODIMENTS, run_demo
    from rwsdk.errors import ValidationError

    if args.workers < 1:
        raise ValidationError("--workers", ">= 1", str(args.workers))
    names = tuple(args.embodiments) if args.embodiments else DEFAULT_EMBODIMENTS
    return run_demo(Path(args.out), as_json=args.json, embodiments=names, workers=args.workers, progress=not args.no_progress)


CORE_COMMANDS = frozenset(
    {"plugins", "inspect", "canonicalize", "retarget", "estimate", "demo", "replay", "render", "check", "new", "models"}
)
"""The core's own sub-commands; the others come from command plugins (:mod:`rwsdk.cli.plugin_commands`)."""


def register(sub: argparse._SubParsersAction, registry: Any = None) -> None:
    """Add every sub-command to ``sub``: the core's, and one per command plugin of ``registry`` (default: installed)."""
    from rwsdk.plugins.protocols import KINDS

    p = sub.add_parser("plugins", help="list installed plugins and their status")
    p.add_argument("--kind", choices=KINDS)
    p.add_argument("--tag", help="only plugins with this tag (embodiments)")
    p.add_argument("--json", action="store_true", help="one JSON document on stdout")
    p.set_defaults(func=cmd_plugins)

    p = sub.add_parser("inspect", help="summarize a recording: frames, fps, hands, objects, body")
    p.add_argument("path", type=Path)
    p.add_argument("--reader", help="reader plugin name (default: the one that recognises PATH)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_inspect)

    p = sub.add_parser("canonicalize", help="express a recording in the canonical action space and save it")
    p.add_argument("path", type=Path)
    p.add_argument("--out", type=Path, required=True, help="output native file (.npz)")
    p.add_argument("--reader")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_canonicalize)

    p = sub.add_parser("retarget", help="retarget a recording to one or more embodiments")
    p.add_argument("path", type=Path)
    p.add_argument(
        "--embodiment",
        "-e",
        nargs="+",
        action="extend",  # `-e panda -e ur5e` and `-e panda ur5e` alike (a repeated flag used to keep only the last)
        required=True,
        metavar="NAME",
        help="embodiment names, or all-arms / all-hands / all-humanoids (repeatable)",
    )
    p.add_argument("--ik-backend", default="builtin", help="builtin (default), pink, mink or placo")
    p.add_argument("--hand", choices=("right", "left"), default="right")
    p.add_argument(
        "--retime", action="store_true",
        help="slow the demo down where velocity limits make an arm lag (embodiments with the retime capability)",
    )  # fmt: skip
    p.add_argument(
        "--resolve-penetration", action="store_true",
        help="move the hands out of the objects first (penetration_resolver of rwsdk-physical; demos with an object mesh)",
    )  # fmt: skip
    p.add_argument("--out", type=Path, help="output directory: NAME/trajectory.npz, NAME/report.json and report.json")
    p.add_argument("--reader")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_retarget)

    p = sub.add_parser("estimate", help="run a video estimator (hand tracks) and save the demo natively")
    p.add_argument("video", type=Path)
    p.add_argument("--out", type=Path, required=True, help="output native file (.npz)")
    p.add_argument("--estimator", help="video estimator plugin (default: the one installed)")
    p.add_argument(
        "--option", "-o", action="append", default=[], metavar="KEY=VALUE", help="estimator option (JSON values), repeatable"
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_estimate)

    p = sub.add_parser("demo", help="run the main job on the bundled real capture (a TACO take): rwsdk run end to end")
    p.add_argument("--out", type=Path, default=Path("rwsdk-demo-out"))
    p.add_argument(
        "--embodiment", "-e", dest="embodiments", nargs="+", action="extend", metavar="NAME",
        help="embodiments or groups (default: all-arms allegro-right inspire-right)",
    )  # fmt: skip
    p.add_argument("--workers", "-j", type=int, default=2, help="processes of the pipeline (default 2)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_demo)
    from rwsdk.cli import check, models, new, plugin_commands, render, replay  # sub-commands in their own modules
    from rwsdk.plugins.registry import default_registry

    plugin_commands.register(sub, default_registry() if registry is None else registry, CORE_COMMANDS)
    replay.register(sub)
    render.register(sub)
    check.register(sub)
    models.register(sub)
    new.register(sub)
