"""The command line as a user meets it: exit codes, one JSON document, one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from core_fixtures import make_demo

import rwsdk


def run(*args: str, check: bool = False) -> subprocess.CompletedProcess:
    proc = subprocess.run([sys.executable, "-m", "rwsdk", *args], capture_output=True, text=True, timeout=120)
    if check and proc.returncode:
        raise AssertionError(proc.stderr)
    return proc


def assert_one_line_error(proc: subprocess.CompletedProcess, *needles: str) -> None:
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    for n in needles:
        assert n in lines[0], lines[0]


def test_version():
    proc = run("--version", check=True)
    assert proc.stdout.strip() == f"rwsdk {rwsdk.__version__}"


def test_plugins_json_is_one_document():
    proc = run("plugins", "--json", check=True)
    doc = json.loads(proc.stdout)
    names = {(p["kind"], p["name"]): p for p in doc["plugins"]}
    assert names[("reader", "native")]["status"] == "loaded"
    assert names[("reader", "native")]["distribution"] == "rwsdk"
    proc = run("plugins", "--kind", "reader", check=True)
    assert proc.stdout.splitlines()[0].split() == ["NAME", "KIND", "DISTRIBUTION", "VERSION", "STATUS", "ERROR"]


def test_inspect_and_canonicalize_a_native_file(tmp_path):
    src = rwsdk.save(make_demo(__import__("numpy").random.default_rng(3), T=45), tmp_path / "demo.npz")
    info = json.loads(run("inspect", str(src), "--json", check=True).stdout)
    assert info["frames"] == 45 and info["fps"] == pytest.approx(30.0)
    assert info["hands"] == [{"side": "right", "valid_frames": 45, "has_wrist_pose": True}]
    assert info["objects"][0]["name"] == "box" and info["provenance"]["reader"] == "native"
    out = tmp_path / "canon.npz"
    doc = json.loads(run("canonicalize", str(src), "--out", str(out), "--json", check=True).stdout)
    assert doc["canonical_frame"]["method"] == "approach"
    canon = rwsdk.load(out)
    assert canon.frame == "canonical" and canon.num_frames == 45
    info = json.loads(run("inspect", str(out), "--json", check=True).stdout)
    assert info["frame"] == "canonical"


def test_errors_are_one_line_and_non_zero(tmp_path):
    assert_one_line_error(run("inspect", str(tmp_path / "missing.npz")), "no such file")
    (tmp_path / "junk.bin").write_bytes(b"\x00\x01junk")
    assert_one_line_error(run("inspect", str(tmp_path / "junk.bin")), "no installed reader recognises")
    assert_one_line_error(run("inspect", str(tmp_path / "junk.bin"), "--reader", "hot4d"), "no reader plugin named 'hot4d'")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"PK\x03\x04truncated")
    assert_one_line_error(run("inspect", str(bad), "--reader", "native"), "bad.npz")
    assert_one_line_error(run("canonicalize", str(bad), "--reader", "native", "--out", str(tmp_path / "o.npz")))
    assert not (tmp_path / "o.npz").exists()


def test_debug_flag_shows_the_traceback(tmp_path):
    proc = run("--debug", "inspect", str(tmp_path / "missing.npz"))
    assert proc.returncode != 0 and "Traceback" in proc.stderr


def test_no_command_prints_help():
    proc = run()
    assert proc.returncode == 2 and "usage: rwsdk" in proc.stderr


def test_a_closed_pipe_stops_quietly():
    """``rwsdk plugins --json | head -c 0``: exit 141 (SIGPIPE), no error line (the reader had left before any write)."""
    import os

    r, w = os.pipe()
    os.close(r)  # a pipe nobody reads: the first write fails with EPIPE
    try:
        proc = subprocess.run([sys.executable, "-m", "rwsdk", "plugins", "--json"], stdout=w, stderr=subprocess.PIPE, timeout=120)
    finally:
        os.close(w)
    err = proc.stderr.decode()
    assert proc.returncode == 141, (proc.returncode, err)
    assert "rwsdk" not in err and "Traceback" not in err and "Broken pipe" not in err, err
