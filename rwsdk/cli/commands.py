"""Sub-commands. Each ``cmd_*`` takes parsed args and returns an exit code."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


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


def cmd_demo(args: argparse.Namespace) -> int:
    from rwsdk.demo import run_demo

    return run_demo(Path(args.out), as_json=args.json)


def register(sub: argparse._SubParsersAction) -> None:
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

    p = sub.add_parser("demo", help="run the main job on the bundled sample data")
    p.add_argument("--out", type=Path, default=Path("rwsdk-demo-out"))
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_demo)
