"""Throughput of the batch pipeline (``rwsdk run``): episodes per minute per core, and the 1 -> 2 worker speed-up.

    python benchmarks/pipeline.py [--demos 12] [--arms panda,ur5e] [--workers 1,2] [--repeats 3] [--render 64x48]
                                  [--augment 2] [--backends local,ray] [--cluster 2 | --address A] [--out pipeline.json]

``--demos`` generated pick-and-place demos (``generate_pick_and_place(seed=i)``) are saved as native files and
run through the real pipeline (:func:`rwsdk_export.pipeline.run_pipeline`, local process-pool backend): read ->
canonicalize -> retarget -> MuJoCo replay -> LeRobot export, one unit per (demo, arm). A one-demo warm-up run
comes first (imports, model loading, no rendering; not timed), then ``--repeats`` rounds of one run per worker count (in the
given order), each run into a fresh output folder and in a forked child of the warmed-up process (no run reuses
the compiled scenes of another); the fastest run of each worker count is the result. An episode is one demo on
one arm. Per run:

    episodes/min/core = episodes kept / (wall [min] x workers)
    frames/min/core   = trajectory frames of the kept episodes / (wall [min] x workers)

with the wall time of the whole ``run_pipeline`` call (units + export). The export stage alone is timed again on
the finished units of the last run (``export_s``); speed-up = best 1-worker wall / best n-worker wall. The load
average before and after each run is recorded: the machine may be shared. ``--render WxH`` adds a third-person
camera stream to the episodes (software GL is slow), ``--randomize SEED`` renders it with visual randomization.
``--augment N`` adds the ``trajectory`` augmenter (N copies per demo, so N + 1 episodes per unit).

``--backends local,ray`` runs each worker count on both backends, side by side: ``ray`` is ``--backend ray`` with a
fresh local instance of that many CPUs (its start and stop are in the wall time, as for a user). ``--cluster N``
starts N one-CPU nodes on this machine (``ray start``, token authentication, as in
``plugins/rwsdk-export/tests/test_export_pipeline_ray_cluster.py``; not timed) and adds one ``cluster`` run per
round with ``--address`` (workers = N); ``--address A`` uses a running cluster instead.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

import rwsdk
from rwsdk.io.native import save

TOML = """
[input]
folder = "{folder}"
[retarget]
embodiments = {arms}
[replay]
mode = "auto"
{render}
{augment}
[export]
formats = ["lerobot"]
out = "{out}"
[run]
workers = 1
"""


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _config(root: Path, folder: Path, arms: list[str], out: str, render: str | None, randomize: int | None, augment: int = 0):
    from rwsdk_export.pipeline import load_config

    block = ""
    if render:
        w, h = (int(v) for v in render.lower().split("x"))
        block = f'[render]\ncameras = ["third_person"]\nwidth = {w}\nheight = {h}'
        block += "" if randomize is None else f"\nrandomize = {randomize}"
    path = root / f"{out}.toml"
    aug = "" if not augment else f'[[augment]]\nname = "trajectory"\noptions = {{ count = {augment}, seed = 0 }}'
    path.write_text(TOML.format(folder=folder, arms=json.dumps(arms), render=block, out=out, augment=aug))
    return load_config(path)


def _timed_child(cfg, workers: int, conn, backend: str = "local", address: str | None = None) -> None:
    from rwsdk_export.pipeline import run_pipeline

    t0 = time.perf_counter()
    s = run_pipeline(cfg, workers=workers, progress=False, backend=backend, address=address)
    wall = time.perf_counter() - t0
    units = [json.loads(p.read_text()) for p in (cfg.out / "work").glob("*/unit.json")]
    s["frames"] = sum(e["report"]["frames"] for u in units for e in u["episodes"])
    conn.send((wall, s))
    conn.close()


def _run(cfg, workers: int, backend: str = "local", address: str | None = None) -> dict:
    """One pipeline run in a forked child: every run starts from the warmed-up parent, none from another run's
    caches (the simulator keeps compiled scenes per demo)."""
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    load0 = os.getloadavg()
    child = ctx.Process(target=_timed_child, args=(cfg, workers, send, "ray" if address else backend, address))
    child.start()
    send.close()  # a child that dies makes recv() raise EOFError instead of waiting forever
    wall, s = recv.recv()
    child.join()
    eps = s["episodes_kept"]
    row = {"backend": backend, "workers": workers, "wall_s": wall, "units": s["units"], "done": s["done"], "failed": s["failed"],
           "episodes": eps, "replay_failed": s["replay_failed"], "episodes_per_min": 60.0 * eps / wall,
           "episodes_per_min_per_core": 60.0 * eps / wall / workers, "frames": s["frames"],
           "frames_per_min_per_core": 60.0 * s["frames"] / wall / workers, "loadavg_before": load0,
           "loadavg_after": os.getloadavg(), "ray": s.get("ray")}  # fmt: skip
    print(f"{backend} workers {workers}: {eps} episodes ({s['failed']} units failed) in {wall:.1f} s -> "
          f"{row['episodes_per_min']:.1f} episodes/min, {row['episodes_per_min_per_core']:.1f} per core, "
          f"{row['frames_per_min_per_core']:.0f} frames/min/core "
          f"(load {load0[0]:.1f} -> {row['loadavg_after'][0]:.1f})", flush=True)  # fmt: skip
    return row


def _start_cluster(n: int, tmp: Path) -> tuple[str, list]:
    """``n`` one-CPU ``ray start`` nodes on this machine (the first the head), token authentication on; sets this
    process's ``RAY_AUTH_*`` so its drivers join. Returns the address and the processes (one session each)."""
    import signal
    import socket
    import subprocess
    import sys

    ray = Path(sys.executable).with_name("ray")
    token = tmp / "token"
    token.write_text(os.urandom(32).hex())
    os.environ.update(RAY_AUTH_MODE="token", RAY_AUTH_TOKEN_PATH=str(token), RAY_USAGE_STATS_ENABLED="0")
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        address = f"127.0.0.1:{sock.getsockname()[1]}"
    common = ["--num-cpus=1", f"--temp-dir={tmp / 'ray'}", "--disable-usage-stats", "--block"]
    head = ["--head", f"--port={address.split(':')[1]}", "--include-dashboard=false"]
    procs = []
    try:
        for k in range(n):
            args = [str(ray), "start", *(head if k == 0 else [f"--address={address}"]), *common]
            procs.append(subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True))
            deadline = time.monotonic() + 180
            while time.monotonic() < deadline:
                r = subprocess.run([str(ray), "status", "--address", address], capture_output=True, text=True, timeout=60)
                if f"/{k + 1}.0 CPU" in r.stdout:
                    break
                time.sleep(0.5)
            else:
                raise RuntimeError(f"ray node {k} did not join {address} within 180 s")
    except BaseException:
        for p in procs:
            os.killpg(p.pid, signal.SIGKILL)
        raise
    return address, procs


def bench(
    demos: int, arms: list[str], workers: list[int], repeats: int, render: str | None, randomize: int | None,
    augment: int = 0, backends: tuple[str, ...] = ("local",), cluster: int = 0, address: str | None = None,
) -> dict:  # fmt: skip
    """Warm-up, then ``repeats`` rounds of one timed pipeline run per (backend, worker count) and per cluster run;
    the JSON-ready result."""
    import signal

    import mujoco
    from rwsdk_export.pipeline.runner import export_all

    procs: list = []
    with tempfile.TemporaryDirectory(prefix="rwsdk_bench_") as tmp:
        root = Path(tmp)
        folder, warm = root / "demos", root / "warm"
        folder.mkdir()
        warm.mkdir()
        for i in range(demos):
            save(rwsdk.generate_pick_and_place(seed=i), folder / f"pp{i:03d}.npz")
        save(rwsdk.generate_pick_and_place(seed=demos), warm / "warm.npz")
        from rwsdk_export.pipeline import run_pipeline

        try:
            if cluster:
                address, procs = _start_cluster(cluster, Path(tempfile.mkdtemp(prefix="rwsdk_rc_")))
            # warms this process (imports, robot models); no frames: a GL context does not survive the forks that follow
            run_pipeline(_config(root, warm, arms, "out_warm", None, None), workers=1, progress=False)
            runs = [(b, n, None) for b in backends for n in workers]
            if address:
                runs.append(("cluster", cluster or 0, address))
            rows = []
            for k in range(repeats):
                for b, n, addr in runs:
                    cfg = _config(root, folder, arms, f"out_r{k}_{b}{n}", render, randomize, augment)
                    rows.append(_run(cfg, n, b, addr))
            last = rows[-1]
            cfg = _config(
                root, folder, arms, f"out_r{repeats - 1}_{last['backend']}{last['workers']}", render, randomize, augment
            )
            t0 = time.perf_counter()
            export_all(cfg)
            export_s = time.perf_counter() - t0
        finally:
            for p in procs:
                os.killpg(p.pid, signal.SIGKILL)
    best: dict[str, dict] = {}
    for r in rows:
        key = f"{r['backend']}{r['workers']}"
        if key not in best or r["wall_s"] < best[key]["wall_s"]:
            best[key] = r
    base = best.get("local1")
    for r in best.values():
        r["speedup_vs_local1"] = base["wall_s"] / r["wall_s"] if base else None
    print(f"export stage alone (LeRobot, {rows[-1]['episodes']} episodes): {export_s:.2f} s", flush=True)
    for r in best.values():
        sp = "" if r["speedup_vs_local1"] is None else f", speed-up vs local 1 worker {r['speedup_vs_local1']:.2f}x"
        print(f"best {r['backend']} with {r['workers']} workers: {r['wall_s']:.1f} s, "
              f"{r['episodes_per_min_per_core']:.1f} episodes/min/core{sp}")  # fmt: skip
    for n in workers:
        if f"local{n}" in best and f"ray{n}" in best:
            print(f"{n} workers: ray / local wall = {best[f'ray{n}']['wall_s'] / best[f'local{n}']['wall_s']:.2f}")
    return {"benchmark": "pipeline", "cpu": _cpu(), "cores": os.cpu_count(), "python": platform.python_version(),
            "mujoco": mujoco.__version__, "demos": demos, "arms": arms, "render": render, "randomize": randomize,
            "augment": augment, "export": ["lerobot"], "backends": list(backends), "cluster": cluster,
            "repeats": repeats, "export_s": export_s, "best": best, "runs": rows}  # fmt: skip


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--demos", type=int, default=12)
    p.add_argument("--arms", default="panda,ur5e")
    p.add_argument("--workers", default="1,2", help="comma-separated worker counts, run in this order")
    p.add_argument("--repeats", type=int, default=3, help="rounds over the worker counts; the fastest run counts")
    p.add_argument("--render", default=None, metavar="WxH", help="add a third-person camera stream of this size")
    p.add_argument("--randomize", type=int, default=None, metavar="SEED", help="with --render: [render] randomize = SEED")
    p.add_argument("--augment", type=int, default=0, metavar="N", help="trajectory augmenter, N copies per demo")
    p.add_argument("--backends", default="local", help="comma-separated: local, ray (a fresh local Ray per run)")
    p.add_argument("--cluster", type=int, default=0, metavar="N", help="also run on N one-CPU ray start nodes here")
    p.add_argument("--address", default=None, help="also run on this running Ray cluster")
    p.add_argument("--out", type=Path, default=None, help="write the result as JSON here")
    a = p.parse_args()
    workers = [int(w) for w in a.workers.split(",")]
    if a.demos < 1 or a.repeats < 1 or any(w < 1 for w in workers):
        p.error("--demos, --repeats and every --workers value must be >= 1")
    backends = tuple(a.backends.split(","))
    if not set(backends) <= {"local", "ray"} or a.augment < 0 or a.cluster < 0 or (a.cluster and a.address):
        p.error("--backends takes local and ray; --augment, --cluster >= 0; --cluster or --address, not both")
    if a.randomize is not None and not a.render:
        p.error("--randomize needs --render")
    if a.render:
        os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen, before mujoco is first imported
    doc = bench(a.demos, a.arms.split(","), workers, a.repeats, a.render, a.randomize, a.augment, backends, a.cluster,
                a.address)  # fmt: skip
    text = json.dumps(doc, indent=2)
    if a.out:
        a.out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
