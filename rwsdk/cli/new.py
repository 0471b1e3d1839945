"""``rwsdk new embodiment NAME --urdf PATH``: generate a ready embodiment plugin distribution."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def cmd_new(args: argparse.Namespace) -> int:
    """Write the distribution and say what to do next."""
    from rwsdk.templates import entry_name, new_embodiment

    meta = {k: v for k, v in (("maker", args.maker), ("licence", args.licence), ("model_licence", args.model_licence),
                              ("upstream", args.upstream), ("title", args.title)) if v}  # fmt: skip
    tips = [t.strip() for t in args.fingertips.split(",") if t.strip()] if args.fingertips else None
    dest = new_embodiment(
        args.name, args.urdf, args.out, kind=args.kind, ee_frame=args.ee_frame, package_dirs=args.package_dir or [], meta=meta,
        side=args.side, fingertips=tips,
    )  # fmt: skip
    entry = entry_name(args.name, args.kind, args.side)
    rid = entry.rsplit("-", 1)[0] if args.kind == "hand" else entry  # the robot directory
    if args.json:
        json.dump({"out": str(dest), "name": entry}, sys.stdout)
        sys.stdout.write("\n")
        return 0
    print(f"wrote {dest}")
    spec = next(dest.glob(f"*/robots/{rid}/spec.toml"), None)
    unfilled = placeholder_keys(spec) if spec is not None else []
    keys = f" and set {', '.join(unfilled)} in robots/{rid}/spec.toml" if unfilled else ""
    print(f"next: put the model's licence text in robots/{rid}/LICENSE{keys}, then")
    if args.kind == "hand":
        print(f"  check the proposed fingertips, palm frame, wrist and scale of robots/{rid}/spec.toml (evidence: README.md)")
    if args.kind == "humanoid":
        print(f"  check the detected [body_map], [feet] and home of robots/{rid}/spec.toml (see its README.md)")
    print(f"  pip install {dest}\n  rwsdk check {entry}")
    return 0


def placeholder_keys(spec: Path) -> list[str]:
    """The dotted keys of ``spec`` (a generated spec.toml) still holding the template's placeholder value."""
    import tomllib

    from rwsdk.embodiments.robot_dir import PLACEHOLDER

    found: list[str] = []

    def walk(value: object, key: str) -> None:
        if isinstance(value, dict):
            for k, v in value.items():
                walk(v, f"{key}.{k}" if key else k)
        elif isinstance(value, list):
            for i, v in enumerate(value):
                walk(v, f"{key}[{i}]")
        elif value == PLACEHOLDER:
            found.append(key)

    walk(tomllib.loads(spec.read_text(encoding="utf-8")), "")
    return found


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``rwsdk new`` (with the ``embodiment`` template) to the sub-command parsers."""
    p = sub.add_parser("new", help="generate a plugin distribution from a template")
    tsub = p.add_subparsers(dest="template", metavar="TEMPLATE", required=True)
    e = tsub.add_parser("embodiment", help="a robot embodiment from its URDF / xacro (a hand: or its MJCF)")
    e.add_argument("name", help="robot name (lower case, digits, single - or _; a hand's may end in -right / -left)")
    e.add_argument("--urdf", type=Path, required=True, help="the robot's .urdf or .xacro (--kind hand: or an MJCF .xml)")
    e.add_argument("--kind", choices=("arm", "hand", "humanoid"), default="arm", help="robot kind (humanoid: body map detected)")
    e.add_argument("--out", type=Path, default=Path("."), help="parent folder of the new distribution (default .)")
    e.add_argument("--ee-frame", help="link the TCP is attached to (default: the deepest link of the actuated chain)")
    e.add_argument("--side", choices=("right", "left"), help="hand: the side the model is (default: from the name, else right)")
    e.add_argument("--fingertips", metavar="LINK,...", help="hand: fingertip links, thumb first, then index, middle, ring, pinky")
    e.add_argument("--package-dir", action="append", type=Path, metavar="DIR", help="folder resolving package:// URIs")
    e.add_argument("--maker", help="robot maker")
    e.add_argument("--licence", help="SPDX licence id of the plugin")
    e.add_argument("--model-licence", help="SPDX licence id of the model files")
    e.add_argument("--upstream", help="where the model file comes from (URL)")
    e.add_argument("--title", help="human-readable robot name")
    e.add_argument("--json", action="store_true")
    e.set_defaults(func=cmd_new)
