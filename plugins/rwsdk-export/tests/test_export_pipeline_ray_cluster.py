"""`rwsdk run --backend ray --address A` on a real 2-node Ray cluster on this machine (issue 21 item 5).

Two `ray start` processes, each with its own raylet and one CPU, token authentication on (Ray 2.60's default for
a head): the head, and a node started in its own mount namespace with an empty tmpfs over the test's folder, so it
sees neither the input demos nor `out/` (checked through `/proc/<pid>/root`). The pipeline runs as the `rwsdk`
CLI in a child process (the driver, on the head's raylet). Checked: every unit done exactly once with the node
that cannot see `out/` doing its share; then, on a fresh output folder, the blind node's process group killed
with SIGKILL mid-run: the run still finishes, 0 units lost, 0 duplicated, the lost units listed as retried; both
exports array-for-array identical to a local `-j 1` run, and a malformed file's units failed at read once each (not
retried). And `--backend ray` without `--address` while this
cluster runs (`RAY_ADDRESS` pointing at it): a fresh local instance. A shell without `unshare`/`mount` rights
skips the module.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

import rwsdk
from rwsdk.io.native import save

pytest.importorskip("ray")

RAY = Path(sys.executable).with_name("ray")
ARMS = ["panda", "ur5e"]
DEMOS = 4
TOML = """
[input]
folder = "{folder}"
[retarget]
embodiments = {arms}
[export]
formats = ["npz"]
out = "{out}"
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _can_unshare() -> bool:
    if not shutil.which("unshare"):
        return False
    d = tempfile.mkdtemp(prefix="rwsdk_ns_")
    try:
        r = subprocess.run(["unshare", "--mount", "sh", "-c", f"mount -t tmpfs tmpfs {d}"], capture_output=True, timeout=30)
        return r.returncode == 0
    finally:
        os.rmdir(d)


def _wait(cond, timeout: float, what: str) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return
        time.sleep(0.5)
    raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")


def _cpus(env: dict[str, str], address: str) -> float:
    r = subprocess.run([str(RAY), "status", "--address", address], env=env, capture_output=True, text=True, timeout=60)
    for line in r.stdout.splitlines():
        if line.strip().endswith(" CPU") and "/" in line:
            return float(line.split("/")[1].split()[0])
    return 0.0


class Cluster:
    def __init__(self, data: Path):
        self.tmp = Path(tempfile.mkdtemp(prefix="rwsdk_ray_"))  # short: Ray's socket paths must stay < 108 chars
        token = self.tmp / "token"
        token.write_text(os.urandom(32).hex())
        self.env = {**os.environ, "RAY_AUTH_MODE": "token", "RAY_AUTH_TOKEN_PATH": str(token), "RAY_USAGE_STATS_ENABLED": "0"}
        self.env.pop("RAY_ADDRESS", None)
        self.address = f"127.0.0.1:{_free_port()}"
        common = ["--num-cpus=1", f"--temp-dir={self.tmp / 'ray'}", "--disable-usage-stats", "--block"]
        self.logs = [open(self.tmp / f"{n}.log", "w") for n in ("head", "node")]  # closed with the cluster
        self.head = subprocess.Popen(
            [str(RAY), "start", "--head", f"--port={self.address.split(':')[1]}", "--include-dashboard=false", *common],
            env=self.env, stdout=self.logs[0], stderr=subprocess.STDOUT, start_new_session=True,
        )  # fmt: skip
        _wait(lambda: _cpus(self.env, self.address) >= 1, 120, "the head node")
        self.data = data
        cmd = " ".join([str(RAY), "start", f"--address={self.address}", *common])
        self.node = subprocess.Popen(  # its own mount namespace: an empty tmpfs over the test's folder
            ["unshare", "--mount", "--propagation", "private", "sh", "-c", f"mount -t tmpfs tmpfs {data} && exec {cmd}"],
            env=self.env, stdout=self.logs[1], stderr=subprocess.STDOUT, start_new_session=True,
        )  # fmt: skip
        _wait(lambda: _cpus(self.env, self.address) >= 2, 120, "the second node")

    def kill_node(self) -> None:
        os.killpg(self.node.pid, signal.SIGKILL)
        self.node.wait(30)

    def close(self) -> None:
        for p in (self.node, self.head):  # a throwaway cluster: its process groups go at once (SIGTERM took 30 s)
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(30)
        for f in self.logs:
            f.close()
        shutil.rmtree(self.tmp, ignore_errors=True)


@pytest.fixture(scope="module")
def data(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("ray_cluster")
    (d / "demos").mkdir()
    for seed in range(DEMOS):
        save(rwsdk.generate_pick_and_place(seed=seed), d / "demos" / f"pp{seed}.npz")
    (d / "demos" / "garbage.npz").write_bytes(b"\x00 not a zip archive")  # fails at read on every arm, every time
    return d


@pytest.fixture(scope="module")
def cluster(data):
    if not _can_unshare():
        pytest.skip("needs unshare --mount (root or user namespaces) for the node that cannot see out/")
    c = Cluster(data)
    try:
        yield c
    finally:
        c.close()


@pytest.fixture(scope="module")
def local(data) -> Path:
    """The reference: the same pipeline with the local backend, one process."""
    from rwsdk_export.pipeline import load_config, run_pipeline

    run_pipeline(load_config(_toml(data, "out_local")), workers=1, progress=False)
    return data / "out_local"


def _toml(data: Path, out: str) -> Path:
    p = data / f"{out}.toml"
    p.write_text(TOML.format(folder=data / "demos", arms=json.dumps(ARMS), out=data / out))
    return p


def _cli(env: dict[str, str], toml: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "rwsdk", "run", str(toml), "--no-progress", "--json", "--backend", "ray", *extra],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=toml.parent,
    )  # fmt: skip


def _finish(proc: subprocess.Popen, timeout: float = 240, rc: int = 1) -> dict:
    out, err = proc.communicate(timeout=timeout)
    assert proc.returncode == rc, err[-3000:]  # 1: the garbage units failed
    return json.loads(out)


def _same_as_local(out: Path, local: Path) -> None:
    """0 lost, 0 duplicated: one manifest line and one unit folder per unit; every exported array equal; the
    garbage file's units failed at read, each recorded once."""
    units = [f"pp{i}__{a}" for i in range(DEMOS) for a in ARMS]
    lines = [json.loads(x) for x in (out / "manifest.jsonl").read_text().splitlines()]
    assert sorted(r["unit"] for r in lines) == sorted(units + [f"garbage__{a}" for a in ARMS])  # each once
    assert all((r["status"], r.get("stage")) == (("failed", "read") if r["unit"].startswith("garbage") else ("done", None))
               for r in lines)  # fmt: skip
    assert sorted(p.name for p in (out / "work").iterdir()) == sorted(units)  # no staging left either
    mine = sorted(p.name for p in (out / "export/npz").glob("*.npz"))
    assert mine == sorted(p.name for p in (local / "export/npz").glob("*.npz")) and len(mine) == len(units)
    for name in mine:
        with np.load(out / "export/npz" / name) as a, np.load(local / "export/npz" / name) as b:
            assert sorted(a.files) == sorted(b.files)
            for k in a.files:
                assert a[k].dtype == b[k].dtype and a[k].shape == b[k].shape, (name, k)
                assert np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind in "fc"), (name, k)


def test_blind_node_needs_no_shared_storage(cluster, data, local):
    node_root = Path(f"/proc/{cluster.node.pid}/root")
    assert (data / "demos").is_dir() and not (node_root / str(data).lstrip("/") / "demos").exists()
    s = _finish(_cli(cluster.env, _toml(data, "out_blind"), "--address", cluster.address))
    assert s["done"] == DEMOS * len(ARMS) and s["failed"] == len(ARMS) and s["retried"] == []
    assert len(s["ray"]["nodes"]) == 2 and all(n > 0 for n in s["ray"]["nodes"].values()), s["ray"]  # both worked
    _same_as_local(data / "out_blind", local)


def test_node_killed_mid_run(cluster, data, local):
    toml = _toml(data, "out_kill")
    proc = _cli(cluster.env, toml, "--address", cluster.address)
    log = data / "out_kill" / "manifest.jsonl"
    _wait(lambda: log.exists() and len(log.read_text().splitlines()) >= 1, 180, "the first finished unit")
    assert len(log.read_text().splitlines()) < DEMOS * len(ARMS)  # mid-run
    cluster.kill_node()
    s = _finish(proc)
    assert s["done"] == DEMOS * len(ARMS) and s["failed"] == len(ARMS)
    assert not any(u.startswith("garbage") for u in s["retried"])  # a bad input is not a lost node
    assert s["retried"] and s["ray"]["lost"] >= 1, s["ray"]  # the units running on the killed node ran again
    assert all(r["error"].startswith(("NodeDiedError", "WorkerCrashedError", "ObjectLostError")) for r in s["ray"]["retried"])
    _same_as_local(data / "out_kill", local)


def test_no_address_is_a_fresh_local_instance(cluster, data):
    """With a `ray start` cluster on the machine and RAY_ADDRESS naming it, no --address still starts a local Ray
    (it used to fail: 'When connecting to an existing cluster, num_cpus and num_gpus must not be provided')."""
    env = {**cluster.env, "RAY_ADDRESS": cluster.address}
    p = data / "one.toml"
    p.write_text(TOML.format(folder=data / "demos", arms='["panda"]', out=data / "out_fresh").replace(
        '[input]\n', '[input]\npattern = "pp0.npz"\n'))  # fmt: skip
    s = _finish(_cli(env, p, "-j", "1"), rc=0)
    assert s["done"] == 1 and s["ray"]["address"] == "local" and len(s["ray"]["nodes"]) == 1
