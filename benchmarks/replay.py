"""Physics replay speed of the MuJoCo simulator plugin: simulated seconds per wall-clock second, one core.

    python benchmarks/replay.py [--arms panda,ur5e,...] [--seeds 5] [--repeats 3] [--mode auto] [--out results.json]

For each arm and generated pick-and-place demo the trajectory is retargeted and the scene compiled
first (not timed); then ``replay`` in ``--mode`` (default ``auto``: physics with the fingers of the model
file or the composed gripper, with the arm spec's ``[sim]`` settings) runs ``--repeats`` times (in
rounds over the seeds) and the fastest pass of each demo counts. The real-time factor is the demo
duration divided by that wall time; the CPU real-time factor divides by the replaying thread's CPU time
instead (``time.thread_time``), which on a shared machine leaves out the time other processes held the
core. The successes of the replays are reported alongside. MuJoCo runs single-threaded here (one core).
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

import rwsdk

ARMS = ("panda", "iiwa7", "so100", "xarm7", "ur5e", "kinova_gen3", "sawyer")


def bench(arms: list[str], seeds: int, repeats: int, mode: str = "auto") -> dict:
    """Per-arm real-time factors (median over seeds of the best of ``repeats``) and replay successes."""
    import mujoco

    sim = rwsdk.get_plugin("simulator", "mujoco")
    rows = []
    for arm in arms:
        emb = rwsdk.get_embodiment(arm)
        cases, used, ok = [], None, 0
        for seed in range(seeds):
            demo = rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=seed))[0]
            traj = rwsdk.retarget(demo, emb)
            rep = sim.replay(emb, traj, demo, mode=mode)  # warm-up: compiles and caches the scene
            used, ok = rep.mode, ok + int(rep.success)
            cases.append((demo, traj, rep.sim_seconds))
        # rounds over the seeds, so a seed's repeats lie seconds apart: on a shared machine a slow spell then
        # costs one repeat of each seed instead of every repeat of one
        times = np.array([[_timed(sim, emb, traj, demo, mode) for demo, traj, _ in cases] for _ in range(repeats)])
        best = times.min(axis=0)  # (seeds, 2) wall, thread CPU [s]
        sim_s = np.array([c[2] for c in cases])
        factors, cpu_factors = sim_s / best[:, 0], sim_s / best[:, 1]
        steps_per_s = sim_s / sim.last_scene.model.opt.timestep / best[:, 0]
        rows.append({"arm": arm, "mode": used, "realtime_factor_median": float(np.median(factors)),
                     "realtime_factor_min": float(np.min(factors)),
                     "cpu_realtime_factor_median": float(np.median(cpu_factors)),
                     "cpu_realtime_factor_min": float(np.min(cpu_factors)),
                     "steps_per_second_median": float(np.median(steps_per_s)),
                     "trials": seeds, "successes": ok})  # fmt: skip
        print(f"{arm:12s} {used:8s} {np.median(factors):7.1f}x real time (min {np.min(factors):.1f}x), CPU time "
              f"{np.median(cpu_factors):6.1f}x (min {np.min(cpu_factors):.1f}x), {ok}/{seeds} succeeded", flush=True)  # fmt: skip
    return {"mujoco": mujoco.__version__, "cpu": platform.processor() or platform.machine(), "timestep_s": 0.002,
            "threads": 1, "repeats": repeats, "results": rows}  # fmt: skip


def _timed(sim, emb, traj, demo, mode: str) -> tuple[float, float]:
    """(wall, thread CPU) seconds of one replay."""
    t0, c0 = time.perf_counter(), time.thread_time()
    sim.replay(emb, traj, demo, mode=mode)
    return time.perf_counter() - t0, time.thread_time() - c0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--arms", default=",".join(ARMS))
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--mode", default="auto", help="simulator mode: auto, physics, weld")
    p.add_argument("--out", type=Path, default=None)
    a = p.parse_args()
    doc = bench(a.arms.split(","), a.seeds, a.repeats, a.mode)
    if a.out:
        a.out.write_text(json.dumps(doc, indent=2))


if __name__ == "__main__":
    main()
