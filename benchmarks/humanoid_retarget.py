"""Humanoid retargeting benchmark: rwsdk-humanoids vs a GMR-style two-stage mink loop, one run.

    python benchmarks/humanoid_retarget.py [--robot g1] [--bvh tests/data/bvh_cmu/131_01.bvh] [--out results.json]
    python benchmarks/humanoid_retarget.py --robot g1 --carry ../shared/data/body_omomo   # a carry take with its object

Both get the same real CMU BVH sequence, canonicalized by rwsdk, and the same scaled targets (rwsdk's
limb-length scaling; :func:`rwsdk.embodiments.humanoid.pipeline.build_targets`). The mink loop is written here the
way GMR (General Motion Retargeting) drives mink: per frame, warm-started from the previous frame, stage 1
solves the root (position + orientation), ankles and wrists, stage 2 all the mapped points plus root and
torso orientation; each stage repeats ``mink.solve_ik`` (daqp, damping 0.5, configuration limits) and
integrates until the task error stops improving by 1 mm or 10 iterations. Its MuJoCo model is compiled
from the same URDF (mesh paths resolved, a free joint added; the MJCF's own free joint for H1), with one
site per body point at the spec's offsets. It has no contact handling: like GMR it follows the human feet.

``--carry DIR``: the sequence is a whole-body carry in the ``smplh_joints`` layout (the OMOMO take: the one
``.npz`` in DIR and its object's mesh ``<object_name>.obj`` beside it) instead of the BVH. Every row then also
gets the ``interaction`` metrics (:func:`rwsdk.embodiments.humanoid.metrics.interaction_metrics`) against the same
retargeted object trajectory (rwsdk's scale policy, built once from the human): the mink loop has no
interaction term (it follows the scaled wrists), ``rwsdk-free`` has its interaction rows off too.

Three rows: ``rwsdk`` (the default: feet locked during contact, floor, self-collision avoided),
``rwsdk-free`` (the same solver with those three and the joint velocity limits off, i.e. the same problem
the mink loop solves: track the points within the position limits) and ``mink-2stage``.

Measured here with one Pinocchio FK for every output (:func:`rwsdk.embodiments.humanoid.metrics.humanoid_metrics`):
ms/frame of the solve (fastest of ``--repeats`` passes; for rwsdk also ``call_ms_per_frame``, its whole
``retarget`` call), keypoint error against the scaled targets, foot sliding on
the contact frames detected from the human, ground penetration. Nothing is hard-coded: every number comes
from this run.
"""

from __future__ import annotations

import argparse
import json
import re
import time
from pathlib import Path

import numpy as np

import rwsdk
from rwsdk.embodiments.humanoid.metrics import humanoid_metrics, interaction_metrics
from rwsdk.embodiments.humanoid.objects import build_interactions
from rwsdk.embodiments.humanoid.pipeline import build_targets
from rwsdk.embodiments.humanoid.sources import body_keypoints

REPO = Path(__file__).resolve().parents[1]


def mujoco_model(emb):
    """The robot as a MuJoCo model with a free root and a site ``rwsdk_<joint>`` per body point."""
    import mujoco

    from rwsdk.embodiments.model_source import resolve

    path, package_dirs = resolve(emb.spec.model)
    if emb.spec.model.format == "urdf":
        text = Path(path).read_text()
        root = Path(package_dirs[0])
        text = re.sub(r'filename="package://([^"]+)"', lambda m: f'filename="{root / m.group(1)}"', text)
        spec = mujoco.MjSpec.from_string(text)
        spec.worldbody.first_body().add_freejoint()
    else:
        spec = mujoco.MjSpec.from_file(str(path))
    for p in emb.spec.body_map:
        spec.body(p.link).add_site(name=f"rwsdk_{p.human}", pos=p.offset.tolist())
    return spec.compile()


def mink_loop(emb, targets, fps: float) -> tuple[np.ndarray, float]:
    """(T, nq) Pinocchio configurations from the two-stage mink loop, and its seconds for the sequence."""
    import mink
    from scipy.spatial.transform import Rotation

    from rwsdk.embodiments.humanoid.pipeline import _placed_home

    hm, spec = emb.model, emb.spec
    model = mujoco_model(emb)
    cfg = mink.Configuration(model)
    names = [p.human for p in spec.body_map]
    point_task = {p.human: mink.FrameTask(f"rwsdk_{p.human}", "site", position_cost=max(p.weight, 1.0), orientation_cost=0.0)
                  for p in spec.body_map if p.weight > 0}  # fmt: skip
    root = mink.FrameTask(spec.base_frame, "body", position_cost=spec.point("pelvis").weight, orientation_cost=2.0)
    torso = mink.FrameTask(spec.torso_frame, "body", position_cost=0.0, orientation_cost=1.0)
    stage1 = [root, *(point_task[n] for n in ("left_ankle", "right_ankle", "left_wrist", "right_wrist"))]
    stage2 = [root, torso, *(t for n, t in point_task.items() if n != "pelvis")]
    limits = [mink.ConfigurationLimit(model)]
    jadr = [model.joint(j).qposadr[0] for j in hm.joints]
    free = next(i for i in range(model.njnt) if model.jnt_type[i] == 0)
    fadr = model.jnt_qposadr[free]
    q0 = _placed_home(hm, targets.points[0, 0], targets.base_rot[0])
    qpos = model.qpos0.copy()
    qpos[fadr : fadr + 3], qpos[fadr + 3 : fadr + 7], qpos[jadr] = q0[:3], q0[[6, 3, 4, 5]], q0[7:]
    cfg.update(qpos)
    dt = 1.0 / fps
    out = np.empty((targets.points.shape[0], hm.model.nq))
    start = time.perf_counter()
    for t in range(len(out)):
        for n, task in point_task.items():
            task.set_target(mink.SE3.from_translation(targets.points[t, names.index(n)]))
        root.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(targets.base_rot[t]), targets.points[t, 0]))
        torso.set_target(mink.SE3.from_rotation(mink.SO3.from_matrix(targets.torso_rot[t])))
        for tasks in (stage1, stage2):
            err = np.inf
            for _ in range(10):
                vel = mink.solve_ik(cfg, tasks, dt, "daqp", damping=0.5, limits=limits)
                cfg.integrate_inplace(vel, dt)
                new = sum(float(np.linalg.norm(task.compute_error(cfg))) for task in tasks)
                if err - new < 1e-3:
                    break
                err = new
        qp = cfg.q
        quat = qp[fadr + 3 : fadr + 7]
        out[t] = np.r_[qp[fadr : fadr + 3], Rotation.from_quat(quat, scalar_first=True).as_quat(), qp[jadr]]
    return out, time.perf_counter() - start


def carry_demo(folder: Path) -> rwsdk.HOIDemo:
    """The smplh_joints carry take in ``folder`` (the reader attaches ``<object_name>.obj`` beside it as the mesh)."""
    (take,) = sorted(folder.glob("*.npz"))
    demo = rwsdk.load_demo(take, reader="smplh_joints")
    if not demo.objects or any(o.mesh is None for o in demo.objects):
        raise SystemExit(f"{take}: a carry take needs an object with its mesh (<object_name>.obj beside it)")
    return demo


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="g1")
    ap.add_argument("--bvh", type=Path, default=REPO / "tests" / "data" / "bvh_cmu" / "131_01.bvh")
    ap.add_argument("--carry", type=Path, help="a folder with a smplh_joints carry take (.npz) and its object's mesh")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    from rwsdk.embodiments.humanoid.model import configurations

    canon, _ = rwsdk.canonicalize(carry_demo(args.carry) if args.carry else rwsdk.load_demo(args.bvh, reader="bvh"))
    emb = rwsdk.get_embodiment(args.robot)
    hm = emb.model
    ts = canon.body.timestamps
    fps = 1.0 / float(np.median(np.diff(ts)))
    best, call = np.inf, np.inf
    for _ in range(args.repeats):
        start = time.perf_counter()
        traj = emb.retarget(canon)
        call = min(call, 1e3 * (time.perf_counter() - start) / len(ts))
        best = min(best, traj.metadata["solver_ms_per_frame"])
    ours = configurations(hm, traj.q)
    free = emb.retarget(
        canon,
        foot_contacts=False,
        ground_weight=0.0,
        self_collision_weight=0.0,
        velocity_limits=False,
        contact_weight=0.0,
        penetration_weight=0.0,
    )
    unconstrained = configurations(hm, free.q)
    kp = body_keypoints(canon.body, tuple(p.human for p in emb.spec.body_map))
    targets, scales = build_targets(emb.spec, hm, kp, ts)
    interactions = ()
    if canon.objects:
        names = [p.human for p in emb.spec.body_map]
        wrists = [names.index(f"{s}_wrist") for s in ("left", "right")]
        interactions = build_interactions(canon.objects, canon.body, kp[:, wrists], targets.points[:, wrists], targets.floor,
                                          scales["leg"], object_scale=emb.spec.object_scale)  # fmt: skip
        arm = tuple(i for i, n in enumerate(names) if n in ("left_wrist", "right_wrist", "left_elbow", "right_elbow"))
    active = np.array([p.weight > 0 for p in emb.spec.body_map])
    mink_best, q_mink = np.inf, None
    for _ in range(args.repeats):
        q_mink, sec = mink_loop(emb, targets, fps)
        mink_best = min(mink_best, 1e3 * sec / len(ts))
    rows = {}
    for name, qs, ms in (("rwsdk", ours, best), ("rwsdk-free", unconstrained, free.metadata["solver_ms_per_frame"]),
                         ("mink-2stage", q_mink, mink_best)):  # fmt: skip
        m, _ = humanoid_metrics(hm, qs, targets.points, active, targets.contact, ts, targets.floor)
        rows[name] = {"ms_per_frame": ms, **m}
        if interactions:
            rows[name]["interaction"] = interaction_metrics(hm, qs, interactions, arm, kp[:, 0])
    rows["rwsdk"]["call_ms_per_frame"] = call  # the whole rwsdk retarget call: contacts, objects, solve, metrics
    r, f, k = rows["rwsdk"], rows["rwsdk-free"], rows["mink-2stage"]
    result = {
        "robot": args.robot, "sequence": str(args.carry.name if args.carry else args.bvh.name), "frames": len(ts), "rows": rows,
        "speedup": k["ms_per_frame"] / r["ms_per_frame"],
        "keypoint_error_ratio": r["keypoint_error_mean_m"] / k["keypoint_error_mean_m"],
        "foot_sliding_ratio": r["foot_sliding_m_per_contact_frame"] / max(k["foot_sliding_m_per_contact_frame"], 1e-12),
        "free_speedup": k["ms_per_frame"] / f["ms_per_frame"],
        "free_keypoint_error_ratio": f["keypoint_error_mean_m"] / k["keypoint_error_mean_m"],
        "free_foot_sliding_ratio": f["foot_sliding_m_per_contact_frame"] / max(k["foot_sliding_m_per_contact_frame"], 1e-12),
    }  # fmt: skip
    print(f"{'':12s} {'ms/frame':>9s} {'kp mean[mm]':>12s} {'kp max[mm]':>11s} {'slide[mm/f]':>12s} {'pen[mm]':>8s}")
    for name, row in rows.items():
        mm = {k: 1e3 * row[k] for k in ("keypoint_error_mean_m", "keypoint_error_max_m", "foot_sliding_m_per_contact_frame")}
        print(
            f"{name:12s} {row['ms_per_frame']:9.2f} {mm['keypoint_error_mean_m']:12.1f} {mm['keypoint_error_max_m']:11.1f} "
            f"{mm['foot_sliding_m_per_contact_frame']:12.2f} {1e3 * row['max_ground_penetration_m']:8.1f}"
        )
    print(f"rwsdk vs mink: speedup {result['speedup']:.2f}x, keypoint error ratio {result['keypoint_error_ratio']:.2f}, "
          f"foot sliding ratio {result['foot_sliding_ratio']:.3f}")  # fmt: skip
    print(f"rwsdk-free vs mink: speedup {result['free_speedup']:.2f}x, keypoint error ratio "
          f"{result['free_keypoint_error_ratio']:.2f}, foot sliding ratio {result['free_foot_sliding_ratio']:.3f}")  # fmt: skip
    print(f"rwsdk's whole retarget call (contacts, objects, solve, metrics): {call:.2f} ms/frame")
    for name, row in rows.items():
        for obj, im in row.get("interaction", {}).items():
            print(f"{name:12s} {obj}: contact frames {im['contact_frames']}, hand-surface mean/max "
                  f"{1e3 * im['hand_to_surface_mean_m']:.1f}/{1e3 * im['hand_to_surface_max_m']:.1f} mm, <= 2 cm "
                  f"{100 * im['within_2cm_fraction']:.0f} %, penetration {1e3 * im['max_penetration_m']:.1f} mm, "
                  f"object deviation mean {1e3 * im['object_deviation_mean_m']:.0f} mm")  # fmt: skip
    if args.out:
        args.out.write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
