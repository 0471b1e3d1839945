"""``rwsdk view PATH [TRAJ ...]``: an interactive browser viewer of a demo and its retargeted robots.

A command plugin (entry point ``view`` in group ``rwsdk.commands``): the core CLI reaches it through the
registry. viser is imported when the command runs, so ``rwsdk --help`` works without it. The server runs
until Ctrl-C.
"""

from __future__ import annotations

import argparse
import sys
import webbrowser
from pathlib import Path

from rwsdk.errors import MissingDependencyError, ValidationError


class ViewCommand:
    """``rwsdk view``: serve the viewer of a demo and trajectories until interrupted."""

    name = "view"
    help = "open a browser viewer of a demo and retargeted trajectories (time slider)"

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        """The ``view`` arguments."""
        p.add_argument("path", type=Path, help="demo (any reader's format) or a native trajectory file")
        p.add_argument("trajectories", type=Path, nargs="*", help="native trajectory files (.npz, from rwsdk retarget --out)")
        p.add_argument("--reader", default=None, help="reader plugin for PATH (default: sniffed)")
        p.add_argument("--host", default="127.0.0.1", help="address the viewer listens on (default 127.0.0.1)")
        p.add_argument(
            "--port", type=int, default=8080, help="port (default 8080; 0: any free port; a busy port: the next free one)"
        )
        p.add_argument("--no-browser", action="store_true", help="do not open a browser; just print the URL")

    def run(self, args: argparse.Namespace) -> int:
        """Serve the viewer of ``args.path`` and ``args.trajectories``; prints its URL."""
        if not 0 <= args.port <= 65535:
            raise ValidationError("--port", "0..65535 (0: any free port)", str(args.port))
        try:
            from rwsdk_viewer.loading import open_viewer  # viser loads here, not at ``rwsdk --help``

            viewer = open_viewer(args.path, args.trajectories, reader=args.reader, host=args.host, port=args.port)
        except ModuleNotFoundError as exc:
            if exc.name != "viser":
                raise
            raise MissingDependencyError("viser", "viser", distribution="rwsdk-viewer") from exc
        url = f"http://{args.host}:{viewer.port}/"
        print(f"viewer at {url} (Ctrl-C to stop)", file=sys.stdout, flush=True)
        if not args.no_browser:
            webbrowser.open(url)
        viewer.play_forever()
        return 0
