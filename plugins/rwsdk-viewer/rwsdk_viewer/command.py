"""``rwsdk view PATH [TRAJ ...]``: an interactive browser viewer of a demo and its retargeted robots.

A command plugin (entry point ``view`` in group ``rwsdk.commands``): the core CLI reaches it through the
registry. viser is imported when the command runs, so ``rwsdk --help`` works without it. The server runs
until Ctrl-C.
"""

from __future__ import annotations

import argparse
import logging
import sys
import warnings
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
        p.add_argument(
            "--log", type=Path, default=None,
            help=f"log file for library warnings and viser's messages (default {default_log()})",
        )  # fmt: skip

    def run(self, args: argparse.Namespace) -> int:
        """Serve the viewer of ``args.path`` and ``args.trajectories``; prints its URL."""
        if not 0 <= args.port <= 65535:
            raise ValidationError("--port", "0..65535 (0: any free port)", str(args.port))
        log = args.log or default_log()
        handler = _log_to(log)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("default")
                logging.captureWarnings(True)  # library warnings (trimesh, pinocchio, MuJoCo) go to the log file
                try:
                    from rwsdk_viewer.loading import open_viewer  # viser loads here, not at ``rwsdk --help``

                    viewer = open_viewer(args.path, args.trajectories, reader=args.reader, host=args.host, port=args.port)
                finally:
                    logging.captureWarnings(False)
        except ModuleNotFoundError as exc:
            if exc.name != "viser":
                raise
            raise MissingDependencyError("viser", "viser", distribution="rwsdk-viewer") from exc
        except BaseException:
            _unlog(handler)
            raise
        url = f"http://{args.host}:{viewer.port}/"
        print(f"viewer at {url} (Ctrl-C to stop; log: {log})", file=sys.stdout, flush=True)
        if not args.no_browser:
            webbrowser.open(url)
        try:
            viewer.play_forever()
        finally:
            _unlog(handler)
        return 0


def default_log() -> Path:
    """``~/.cache/rwsdk/view.log``: where ``rwsdk view`` writes warnings and viser's messages by default."""
    return Path.home() / ".cache" / "rwsdk" / "view.log"


def _log_to(path: Path) -> logging.Handler:
    """A file handler on the ``rwsdk_viewer`` and ``py.warnings`` loggers (nothing reaches the terminal)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handler = logging.FileHandler(path, encoding="utf-8")
    except OSError as exc:
        raise ValidationError("--log", "a file this user can write", f"{path}: {exc.strerror}") from None
    handler.setFormatter(logging.Formatter("%(asctime)s %(name)s %(levelname)s %(message)s"))
    for name in ("rwsdk_viewer", "py.warnings"):
        logger = logging.getLogger(name)
        logger.addHandler(handler)
        logger.setLevel(logging.INFO)
        logger.propagate = False
    return handler


def _unlog(handler: logging.Handler) -> None:
    for name in ("rwsdk_viewer", "py.warnings"):
        logger = logging.getLogger(name)
        logger.removeHandler(handler)
        logger.setLevel(logging.NOTSET)
        logger.propagate = True
    handler.close()
