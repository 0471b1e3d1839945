"""``rwsdk view``: the command this distribution contributes through its ``rwsdk.commands`` entry point."""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
import urllib.request

import pytest
from rwsdk_viewer.command import ViewCommand
from viewer_testlib import free_port, write_files

from rwsdk.cli.main import build_parser
from rwsdk.errors import FileFormatError, ValidationError

pytest.importorskip("viser")


def _parser() -> argparse.ArgumentParser:
    return build_parser()


def test_arguments() -> None:
    args = _parser().parse_args(["view", "demo.npz", "a.npz", "b.npz", "--port", "9001", "--no-browser"])
    assert (str(args.path), [str(p) for p in args.trajectories], args.port, args.no_browser) == (
        "demo.npz",
        ["a.npz", "b.npz"],
        9001,
        True,
    )
    assert isinstance(args.func.__self__, ViewCommand)
    defaults = _parser().parse_args(["view", "demo.npz"])
    assert (defaults.trajectories, defaults.port, defaults.no_browser, defaults.host) == ([], 8080, False, "127.0.0.1")


def test_bad_arguments(tmp_path) -> None:
    bad_port = _parser().parse_args(["view", str(tmp_path / "x.npz"), "--port", "70000", "--no-browser"])
    with pytest.raises(ValidationError, match="--port"):
        bad_port.func(bad_port)
    missing = _parser().parse_args(["view", str(tmp_path / "missing.npz"), "--port", str(free_port()), "--no-browser"])
    with pytest.raises(FileFormatError, match=r"missing\.npz"):
        missing.func(missing)


def test_serves_the_page(tmp_path) -> None:
    demo_path, traj_paths = write_files(tmp_path, ("so100",))
    port = free_port()
    argv = [sys.executable, "-m", "rwsdk", "view", str(demo_path), *map(str, traj_paths), "--port", str(port), "--no-browser"]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        line = ""
        deadline = time.monotonic() + 90
        while "viewer at" not in line and time.monotonic() < deadline and proc.poll() is None:
            line = proc.stdout.readline()
        assert f"viewer at http://127.0.0.1:{port}/" in line, f"no URL line (rc {proc.poll()})"
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=20) as r:
            page = r.read().decode()
        assert r.status == 200 and "<html" in page.lower()
    finally:
        proc.terminate()
        proc.wait(timeout=20)
