"""``rwsdk`` entry point: argument parsing and one-line error reporting."""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from collections.abc import Iterator, Sequence
from typing import Any

from rwsdk._version import __version__
from rwsdk.errors import RwsdkError


def build_parser(registry: Any = None) -> argparse.ArgumentParser:
    """The ``rwsdk`` parser: the core's sub-commands and those of the command plugins of ``registry`` (default: installed)."""
    from rwsdk.cli import commands

    parser = argparse.ArgumentParser(prog="rwsdk", description="Cross-embodiment retargeting of human hand-object interaction.")
    parser.add_argument("--version", action="version", version=f"rwsdk {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the full traceback on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands.register(sub, registry)
    return parser


@contextlib.contextmanager
def native_output_to_stderr() -> Iterator[None]:
    """Keep stdout for rwsdk's own output (tables, the one JSON document).

    Native libraries (Pinocchio's parsers, MuJoCo) print warnings straight to file descriptor 1;
    during a command fd 1 points at stderr, while Python's ``sys.stdout`` writes to the real stdout.
    """
    try:
        sys.stdout.flush()
        saved = os.dup(1)
    except (OSError, ValueError):  # no real stdout (embedded use): nothing to protect
        yield
        return
    os.dup2(2, 1)
    real = os.fdopen(os.dup(saved), "w", buffering=1)
    old, sys.stdout = sys.stdout, real
    try:
        yield
    finally:
        real.flush()
        sys.stdout = old
        os.dup2(saved, 1)
        os.close(saved)
        real.close()


def main(argv: Sequence[str] | None = None, registry: Any = None) -> int:
    """Run ``rwsdk`` with ``argv`` (default: the process's arguments); the exit code."""
    parser = build_parser(registry)
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stderr)
        return 2
    try:
        with native_output_to_stderr():
            return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("rwsdk: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader left (`rwsdk plugins --json | head`): stop quietly, as shell tools do
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # Python would report the pipe again when it flushes stdout at exit
        return 141  # 128 + SIGPIPE
    except (RwsdkError, OSError) as exc:
        if args.debug:
            raise
        print(f"rwsdk {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except Exception as exc:  # an unexpected failure still gets one line, never a bare traceback
        if args.debug:
            raise
        print(
            f"rwsdk {args.command}: internal error: {type(exc).__name__}: {exc} (rerun with --debug for the traceback)",
            file=sys.stderr,
        )
        return 3


if __name__ == "__main__":
    sys.exit(main())
