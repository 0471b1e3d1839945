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


def test_a_failed_start_is_one_line_and_exit_1(tmp_path) -> None:
    """An address the machine cannot listen on: one error line, exit 1, nothing printed as if it served (viser alone
    retried 1000 ports, printed '(viser) Server stopped' and hung)."""
    _, traj_paths = write_files(tmp_path, ("so100",))
    argv = [sys.executable, "-m", "rwsdk", "view", str(traj_paths[0]), "--host", "192.0.2.1", "--no-browser",
            "--log", str(tmp_path / "view.log")]  # fmt: skip
    done = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert done.returncode == 1
    assert done.stdout == "" and "viser" not in done.stderr and "http" not in done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rwsdk view: error: --host") and "192.0.2.1" in lines[0], done.stderr


def test_serves_the_page(tmp_path) -> None:
    demo_path, traj_paths = write_files(tmp_path, ("so100",))
    port = free_port()
    log = tmp_path / "view.log"
    argv = [sys.executable, "-m", "rwsdk", "view", str(demo_path), *map(str, traj_paths), "--port", str(port), "--no-browser",
            "--log", str(log)]  # fmt: skip
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = ""
        deadline = time.monotonic() + 90
        while "viewer at" not in line and time.monotonic() < deadline and proc.poll() is None:
            line = proc.stdout.readline()
        assert f"viewer at http://127.0.0.1:{port}/" in line, f"no URL line (rc {proc.poll()})"
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=20) as r:
            page = r.read().decode()
        assert r.status == 200 and "<html" in page.lower()
        assert line.startswith("viewer at") and "╭" not in line  # our one line; viser's URL box went to the log
    finally:
        proc.terminate()
        _, err = proc.communicate(timeout=20)
    assert err == "", f"the terminal got: {err!r}"  # warnings and viser's messages are in the log, not on stderr
    assert "viser" in log.read_text()


def test_demo_prints_the_view_command(tmp_path, capsys) -> None:
    """The ``rwsdk view`` line ``rwsdk demo`` ends with (``rwsdk.demo._print_view``, on the files the demo writes:
    ``demo.npz`` and ``<embodiment>/trajectory.npz``) parses with the view parser and opens those files."""
    import shlex

    from rwsdk_viewer.loading import open_viewer
    from viewer_testlib import demo, trajectory

    import rwsdk
    from rwsdk.demo import _print_view

    out = tmp_path / "out"
    rwsdk.save(rwsdk.canonicalize(demo())[0], out / "demo.npz")
    rwsdk.save(trajectory("so100"), out / "so100" / "trajectory.npz")
    _print_view(out, ["so100"])
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("view it: "))
    argv = shlex.split(line.removeprefix("view it: "))
    assert argv[:2] == ["rwsdk", "view"]
    args = _parser().parse_args(argv[1:])
    assert args.path == out / "demo.npz" and args.trajectories == [out / "so100" / "trajectory.npz"]
    viewer = open_viewer(args.path, args.trajectories, port=free_port())
    try:
        assert [r.traj.embodiment for r in viewer._robots] == ["so100"]
    finally:
        viewer.stop()
