"""Arm IK benchmark: the same 300-frame TCP sequences through every IK backend, on each arm, in one run.

    .venv/bin/python benchmarks/arm_ik.py                              # Panda + UR5 (example-robot-data)
    .venv/bin/python benchmarks/arm_ik.py --models panda-erd ur5e all-arms --json-out ik.json

``--models`` takes the arms built here from example-robot-data (``panda-erd``, ``ur5-erd``), any installed
embodiment plugin of kind ``arm`` (its ``.model`` RobotModel, ``rwsdk.get_plugin("embodiment", name)``), and
``all-arms`` for every installed embodiment of kind ``arm``. Other kinds are left out with a printed reason
(``skipped`` rows): an arm + hand composite such as ``ur5e-inspire-right`` (tagged ``arm``) mounts an arm that is
benchmarked under its own name (the same model, the same numbers), and its hand has no TCP IK to time
(``benchmarks/hand_retarget.py`` times the hands).

Sequences (reachable by construction, the solvers only see the TCP poses): the TCP path of a smooth
joint-space motion around the arm's home posture (each joint a sinusoid of 0.25 rad with its own
frequency and phase) over 300 frames ("smooth": 1 period; "fast": 4 periods, four times the per-frame
motion). Every backend starts from the same q_init (home + 0.05 rad) with the same IKOptions
(0.1 mm / 1 mrad tolerances, self-collision off so every backend does the same work; the built-in solver
is also timed with the collision check on). Each (arm, sequence, backend) is run once to warm up
(numba cache load, solver set-up) and then ``--repeat`` times (runs under 0.3 s in total are repeated up
to 30 times); the fastest run is reported. Residuals
are re-checked with Pinocchio FK (``IKResult.check``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
from dataclasses import replace
from importlib import metadata
from typing import Any

import numpy as np

BUILTIN_ARMS = {
    "panda-erd": ("panda_description/urdf/panda.urdf", "panda_hand_tcp", [0.0, -0.4, 0.0, -2.0, 0.0, 1.6, 0.8]),
    "ur5-erd": ("ur_description/urdf/ur5_robot.urdf", "tool0", [0.0, -1.6, 1.6, -1.6, -1.6, 0.0]),
}
VARIANTS = {"smooth": 1.0, "fast": 4.0}


def not_an_arm(name: str) -> str | None:
    """Why embodiment ``name`` is not benchmarked here (its kind is not ``arm``), or None for an arm."""
    import rwsdk

    info = rwsdk.get_plugin("embodiment", name).info()
    kind = info.get("kind")
    if kind == "arm":
        return None
    if isinstance(info.get("arm"), dict):  # a composite reports its parts' info
        arm = info["arm"].get("id")
        return f"kind {kind!r}: its arm {arm!r} is benchmarked under its own name (same model); the hand has no TCP IK"
    return f"kind {kind!r}: no single TCP chain to solve (see benchmarks/hand_retarget.py, humanoid_retarget.py)"


def load_arm(name: str) -> tuple[Any, np.ndarray]:
    """(RobotModel, home q) of a built-in arm or an embodiment plugin of kind ``arm``."""
    from rwsdk.kinematics import RobotModel, example_robot

    if name in BUILTIN_ARMS:
        rel, ee, home = BUILTIN_ARMS[name]
        return RobotModel.from_file(example_robot(rel), ee_frame=ee, name=name), np.array(home)
    import rwsdk

    plugin = rwsdk.get_plugin("embodiment", name)
    model = plugin.model
    spec = getattr(plugin, "spec", None)
    home = getattr(spec, "home", None)
    return model, np.asarray(home if home is not None else model.neutral(), dtype=float)


def expand(names: list[str]) -> list[str]:
    """Replace ``all-arms`` by every installed embodiment tagged ``arm`` (sorted; those of another kind, such as
    an arm + hand composite, stay in the list and are skipped with their reason), keep the rest."""
    out: list[str] = []
    for name in names:
        if name == "all-arms":
            import rwsdk

            out += sorted(r.name for r in rwsdk.list_plugins("embodiment") if "arm" in r.tags and r.status == "loaded")
        else:
            out.append(name)
    return list(dict.fromkeys(out))


def joint_path(model: Any, home: np.ndarray, frames: int, periods: float) -> np.ndarray:
    """(frames, n) smooth joint motion around home, clipped 0.05 rad inside the limits."""
    s = np.linspace(0.0, 1.0, frames)[:, None]
    k = np.arange(model.nq)[None, :]
    Q = home + 0.25 * np.sin(2 * np.pi * periods * s * (1.0 + 0.15 * k) + 0.7 * k)
    return np.clip(Q, model.lower + 0.05, model.upper - 0.05)


def run_one(model: Any, targets: np.ndarray, q_init: np.ndarray, backend: str, options: Any, repeat: int) -> dict[str, Any]:
    from rwsdk.ik import solve_sequence

    solve_sequence(model, targets, backend=backend, q_init=q_init, options=options)  # warm-up
    best, spent, runs = None, 0.0, 0
    while runs < repeat or (spent < 0.3 and runs < 30):  # cheap runs are repeated more: min of noisy timings
        res = solve_sequence(model, targets, backend=backend, q_init=q_init, options=options)
        spent, runs = spent + res.seconds, runs + 1
        if best is None or res.seconds < best.seconds:
            best = res
    best.check()
    return {
        "ms_per_frame": best.ms_per_frame,
        "converged": float(best.converged.mean()),
        "max_pos_err_m": float(best.pos_err.max()),
        "max_rot_err_rad": float(best.rot_err.max()),
        "mean_iterations": float(best.iterations.mean()),
        "runs": runs,
        "self_collisions": int(best.self_collision.sum()) if best.collision_checked else None,
    }


def machine() -> dict[str, Any]:
    versions = {}
    for dist in ("numpy", "numba", "pin", "pin-pink", "mink", "mujoco", "placo", "qpsolvers", "daqp"):
        try:
            versions[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            versions[dist] = None
    return {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
            "cpu_count": os.cpu_count(), "python": sys.version.split()[0], "versions": versions}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    from rwsdk.ik import IKOptions, available_backends

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--models", nargs="+", default=sorted(BUILTIN_ARMS))
    ap.add_argument("--backends", nargs="+", default=[n for n, i in available_backends().items() if i.installed])
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json-out", default=None)
    args = ap.parse_args(argv)
    base = IKOptions(avoid_self_collision=False)
    rows = []
    for name in expand(args.models):
        why = None if name in BUILTIN_ARMS else not_an_arm(name)
        if why is not None:
            rows.append({"model": name, "variant": "-", "backend": "-", "skipped": why})
            continue
        try:
            model, home = load_arm(name)
        except Exception as exc:  # a plugin that cannot build its model is reported, not hidden
            rows.append({"model": name, "variant": "-", "backend": "-", "error": f"{type(exc).__name__}: {exc}"})
            continue
        for variant, periods in VARIANTS.items():
            Q = joint_path(model, home, args.frames, periods)
            targets = model.fk_batch(Q)
            q_init = np.clip(Q[0] + 0.05, model.lower, model.upper)
            runs = [(b, b, base) for b in args.backends]
            if "builtin" in args.backends and model.has_collision_geometry:
                runs.append(("builtin+collision", "builtin", replace(base, avoid_self_collision=True)))
            for label, backend, options in runs:
                try:
                    row = run_one(model, targets, q_init, backend, options, args.repeat)
                except Exception as exc:  # a backend that cannot run this arm is reported, not hidden
                    row = {"error": f"{type(exc).__name__}: {exc}"}
                rows.append({"model": name, "variant": variant, "backend": label, **row})
    ref = {(r["model"], r["variant"]): r["ms_per_frame"] for r in rows if r["backend"] == "builtin" and "ms_per_frame" in r}
    for r in rows:
        if "ms_per_frame" in r and (r["model"], r["variant"]) in ref:
            r["x_builtin"] = r["ms_per_frame"] / ref[(r["model"], r["variant"])]
    print_table(rows)
    if args.json_out:
        with open(args.json_out, "w") as f:
            json.dump({"machine": machine(), "frames": args.frames, "repeat": args.repeat, "rows": rows}, f, indent=2)
    return 0


COLUMNS = (("model", "<12", "model"), ("seq", "<7", "variant"), ("backend", "<18", "backend"),
           ("ms/frame", ">9.4f", "ms_per_frame"), ("x builtin", ">9.1f", "x_builtin"),
           ("conv %", ">7.1f", "conv_pct"), ("max pos mm", ">10.4f", "pos_mm"),
           ("max rot mrad", ">12.4f", "rot_mrad"), ("iters", ">6.2f", "mean_iterations"))  # fmt: skip


def print_table(rows: list[dict[str, Any]]) -> None:
    """One line per (arm, sequence, backend); errors and skip reasons printed in place of numbers."""
    head = " ".join(f"{title:{fmt[0]}{fmt[1:].split('.')[0].rstrip('sf')}}" for title, fmt, _ in COLUMNS)
    print(head)
    print("-" * len(head))
    for r in rows:
        if "error" in r or "skipped" in r:
            why = r["error"] if "error" in r else f"skipped: {r['skipped']}"
            print(f"{r['model']:<12} {r['variant']:<7} {r['backend']:<18} {why}")
            continue
        shown = {**r, "conv_pct": 100 * r["converged"], "pos_mm": 1e3 * r["max_pos_err_m"]}
        shown["rot_mrad"] = 1e3 * r["max_rot_err_rad"]
        shown.setdefault("x_builtin", float("nan"))
        print(" ".join(f"{shown[key]:{fmt}}" for _, fmt, key in COLUMNS))


if __name__ == "__main__":
    raise SystemExit(main())
