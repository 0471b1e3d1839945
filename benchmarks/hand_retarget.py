"""Hand retargeting benchmark: rwsdk-hands vs dex-retargeting on the same 621 real frames and robot.

    python benchmarks/hand_retarget.py [--hand allegro-right] [--env DIR] [--out results.json]

dex-retargeting runs in its OWN virtual environment (created on first use under ``--env``, default
``~/.cache/rwsdk/bench/dex-retargeting-0.5.0``, pinned versions below) through a small worker script
this file writes there; nothing of dex-retargeting is imported here or copied into rwsdk. Both tools
get the same URDF (example-robot-data's, plus one massless fixed link ``rwsdk_wrist`` at the hand's
wrist point so dex-retargeting's vector objective can use it as an origin), the same targets and the
same scaling. Each tool is timed ``--repeats`` times over all frames, the fastest pass counts.
Fingertip errors of both outputs are measured here with one Pinocchio FK against the
scaled human fingertips. dex-retargeting's low-pass filter is off (``low_pass_alpha: 1``) so both
report the optimizer's own output; its other settings are its defaults.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

# six: imported by dex-retargeting 0.5.0 but not declared; torch: imported by its optimizer, not declared either
DEX_PINS = [
    "dex-retargeting==0.5.0",
    "numpy==2.3.5",
    "pin==3.8.0",
    "nlopt==2.11.0",
    "anytree==2.13.0",
    "lxml==6.1.3",
    "pytransform3d==3.17.0",
    "pyyaml==6.0.3",
    "six==1.17.0",
    "torch==2.13.0",
    "cmeel-urdfdom==4.0.1",
    "cmeel-tinyxml2==10.0.0",
]  # the urdfdom pin 3.8.0 was built against
SAMPLE = Path(__file__).resolve().parents[1] / "rwsdk" / "samples" / "mediapipe_right_hand" / "right_hand_keypoints.npy"

WORKER = """
import json, sys, time
import numpy as np
from dex_retargeting.retargeting_config import RetargetingConfig

job = json.load(open(sys.argv[1]))
data = np.load(job["inputs"])
out = {}
for kind in job["kinds"]:
    cfg = RetargetingConfig.load_from_file(job["configs"][kind])
    retargeting = cfg.build()
    ref = data[kind]
    retargeting.retarget(ref[0])  # warm-up (builds the NLopt problem)
    if hasattr(retargeting, "reset"):
        retargeting.reset()
    best = None
    for _ in range(job["repeats"]):  # the best of several passes: the least disturbed by other load
        if hasattr(retargeting, "reset"):
            retargeting.reset()
        q = []
        t0 = time.perf_counter()
        for r in ref:
            q.append(retargeting.retarget(r))
        dt = time.perf_counter() - t0
        best = dt if best is None else min(best, dt)
    dt = best
    out[kind] = {"q": np.asarray(q).tolist(), "joint_names": list(retargeting.joint_names), "seconds": dt}
json.dump(out, open(job["output"], "w"))
"""


def ensure_env(env: Path) -> Path:
    """The benchmark venv's python, creating the venv with the pinned packages when missing."""
    py = env / "bin" / "python"
    stamp = env / "rwsdk-pins.txt"
    if py.is_file() and stamp.is_file() and stamp.read_text().split() == DEX_PINS:
        return py
    env.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run(
        [
            sys.executable if sys.prefix == sys.base_prefix else str(Path(sys.base_prefix) / "bin" / "python3"),
            "-m",
            "venv",
            str(env),
        ],
        check=True,
    )
    subprocess.run([str(py), "-m", "pip", "install", "-q", *DEX_PINS], check=True)
    stamp.write_text("\n".join(DEX_PINS))
    return py


def derived_urdf(emb, work: Path) -> Path:
    """The hand's URDF plus a fixed link ``rwsdk_wrist`` at the spec's wrist point (palm frame)."""
    from rwsdk.embodiments.model_source import resolve

    src, _ = resolve(emb.side_spec.model)
    if emb.side_spec.model.format != "urdf":
        raise SystemExit(f"{emb.name}: dex-retargeting needs a URDF, the model is {emb.side_spec.model.format}")
    x, y, z = emb.side_spec.wrist[:3, 3]
    link = (
        f'<link name="rwsdk_wrist"/><joint name="rwsdk_wrist_joint" type="fixed"><parent link="{emb.side_spec.palm_frame}"/>'
        f'<child link="rwsdk_wrist"/><origin xyz="{x} {y} {z}" rpy="0 0 0"/></joint>'
    )
    text = src.read_text().replace("</robot>", link + "\n</robot>")
    out = work / src.name
    out.write_text(text)
    return out


def configs(emb, urdf: Path, work: Path) -> dict[str, Path]:
    """dex-retargeting YAML configs for the rwsdk ``position`` and ``vector`` objectives (same terms)."""
    sd = emb.side_spec
    tips = [sd.points[i] for i in emb.tip_indices]
    thumb = next(p for p in tips if p.finger == "thumb")
    others = [p for p in tips if p.finger != "thumb"]
    s = emb.spec.scaling
    pos = {
        "type": "position",
        "urdf_path": str(urdf),
        "target_joint_names": None,
        "target_link_names": [p.frame for p in tips],
        "target_link_human_indices": [p.keypoint for p in tips],
        "add_dummy_free_joint": False,
        "low_pass_alpha": 1.0,
    }
    vec = {
        "type": "vector",
        "urdf_path": str(urdf),
        "wrist_link_name": "rwsdk_wrist",
        "target_origin_link_names": ["rwsdk_wrist"] * len(tips) + [thumb.frame] * len(others),
        "target_task_link_names": [p.frame for p in tips] + [p.frame for p in others],
        "target_link_human_indices": [[0] * len(tips) + [thumb.keypoint] * len(others), [p.keypoint for p in tips + others]],
        "scaling_factor": s,
        "low_pass_alpha": 1.0,
    }
    out = {}
    for kind, cfg in (("position", pos), ("vector", vec)):
        path = work / f"{emb.name}_{kind}.yml"
        path.write_text(json.dumps({"retargeting": cfg}, indent=1))  # JSON is valid YAML
        out[kind] = path
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--hand", default="allegro-right")
    ap.add_argument("--env", type=Path, default=Path.home() / ".cache" / "rwsdk" / "bench" / "dex-retargeting-0.5.0")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--repeats", type=int, default=3, help="timed passes per tool; the fastest counts")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    from rwsdk_hands import load_embodiment

    from rwsdk.embodiments.hand.objectives import human_in_palm
    from rwsdk.embodiments.hand.wrist import in_wrist_frame, wrist_frames

    emb = load_embodiment(args.hand)
    kp = np.load(SAMPLE)
    local = in_wrist_frame(kp, wrist_frames(kp, emb.side))
    sd = emb.side_spec
    h = human_in_palm(sd, local, emb.spec.scaling)  # (T, 21, 3) palm frame, scaled
    tip_kp = [sd.points[i].keypoint for i in emb.tip_indices]
    target_tips = h[:, tip_kp]
    py = ensure_env(args.env)
    work = args.env / "work"
    work.mkdir(exist_ok=True)
    cfg = configs(emb, derived_urdf(emb, work), work)
    # dex-retargeting inputs: position -> robot-frame targets; vector -> human vectors (it scales them itself)
    thumb = next(p.keypoint for p in (sd.points[i] for i in emb.tip_indices) if p.finger == "thumb")
    others = [k for k in tip_kp if k != thumb]
    R = sd.wrist[:3, :3]
    human_palm_axes = np.einsum("ij,tkj->tki", R, local)  # unscaled, palm axes
    vec = np.concatenate([human_palm_axes[:, tip_kp], human_palm_axes[:, others] - human_palm_axes[:, [thumb]]], axis=1)
    np.savez(work / "inputs.npz", position=target_tips, vector=vec)
    job = {
        "inputs": str(work / "inputs.npz"),
        "kinds": ["position", "vector"],
        "configs": {k: str(v) for k, v in cfg.items()},
        "output": str(work / "dex_out.json"),
        "repeats": args.repeats,
    }
    (work / "job.json").write_text(json.dumps(job))
    (work / "worker.py").write_text(WORKER)
    subprocess.run([str(py), str(work / "worker.py"), str(work / "job.json")], check=True)
    dex = json.loads((work / "dex_out.json").read_text())
    rows = []
    for kind in ("position", "vector"):
        emb.solve_keypoints(local[:10], objective=kind)  # JIT warm-up
        ours_s = np.inf
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            res = emb.solve_keypoints(local, objective=kind)
            ours_s = min(ours_s, time.perf_counter() - t0)
        names = list(emb.kinematics.names)
        dq = np.asarray(dex[kind]["q"])
        col = [dex[kind]["joint_names"].index(n) for n in names]
        q_dex = dq[:, col]
        e_ours = np.linalg.norm(emb.points(res.q)[:, emb.tip_indices] - target_tips, axis=-1)
        e_dex = np.linalg.norm(emb.points(q_dex)[:, emb.tip_indices] - target_tips, axis=-1)
        lo, hi = emb.joint_limits()
        row = {
            "hand": emb.name,
            "objective": kind,
            "frames": len(kp),
            "rwsdk_ms_per_frame": 1e3 * ours_s / len(kp),
            "dex_ms_per_frame": 1e3 * dex[kind]["seconds"] / len(kp),
            "rwsdk_tip_err_mean_m": float(e_ours.mean()),
            "rwsdk_tip_err_max_m": float(e_ours.max()),
            "dex_tip_err_mean_m": float(e_dex.mean()),
            "dex_tip_err_max_m": float(e_dex.max()),
            "rwsdk_jitter_rad": float(np.abs(np.diff(res.q, 2, axis=0)).mean()),
            "dex_jitter_rad": float(np.abs(np.diff(q_dex, 2, axis=0)).mean()),
            "dex_limit_violations": int(((q_dex < lo - 1e-6) | (q_dex > hi + 1e-6)).any(axis=1).sum()),
        }
        row["speedup"] = row["dex_ms_per_frame"] / row["rwsdk_ms_per_frame"]
        row["error_ratio_rwsdk_over_dex"] = row["rwsdk_tip_err_mean_m"] / row["dex_tip_err_mean_m"]
        rows.append(row)
    print(
        f"{'hand':14s} {'objective':9s} {'rwsdk ms/f':>10s} {'dex ms/f':>9s} {'speedup':>8s} "
        f"{'rwsdk err mean/max [mm]':>24s} {'dex err mean/max [mm]':>22s} {'err ratio':>9s}"
    )
    for r in rows:
        print(
            f"{r['hand']:14s} {r['objective']:9s} {r['rwsdk_ms_per_frame']:10.3f} {r['dex_ms_per_frame']:9.3f} "
            f"{r['speedup']:7.1f}x "
            f"{1e3 * r['rwsdk_tip_err_mean_m']:12.2f} / {1e3 * r['rwsdk_tip_err_max_m']:6.2f}   "
            f"{1e3 * r['dex_tip_err_mean_m']:10.2f} / {1e3 * r['dex_tip_err_max_m']:6.2f} {r['error_ratio_rwsdk_over_dex']:9.3f}"
        )
    if args.out:
        args.out.write_text(json.dumps({"rows": rows, "dex_env": str(args.env), "dex_pins": DEX_PINS}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
