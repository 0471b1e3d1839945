"""Contact-aware hand retargeting on the real TACO grasp: cost with and without contact, and what contact buys.

    python benchmarks/hand_contact.py [--hands allegro-right shadow-right ...] [--repeats 3] [--out results.json]

Per hand, in one run on this machine: ``retarget`` without contact on the bundled 621 MediaPipe frames (the
<= 0.25 ms/frame target of issue 18) and on the 135 TACO frames, and ``retarget(contact=True)`` on TACO
(reflected: the take's "right" MANO hand is a left hand's mirror image, see ``rwsdk.embodiments.hand.reflect``).
Each is timed ``--repeats`` times (best counts; wall and this process's CPU time, since other load inflates wall).
Contact quality is measured by ``trimesh.proximity.closest_point`` (exact, independent of the solver's query) on
the robot fingertips by Pinocchio FK, over the (frame, tip) pairs where the human's tip is in contact (the
documented hysteresis: enter < 10 mm, leave > 15 mm), for the plain and the contact-aware result.

dex-retargeting has no object or contact term (its optimizers take human keypoints only), so the with-contact cost
has no equivalent there; the plain-retargeting comparison with it is ``benchmarks/hand_retarget.py``. What a user
would otherwise call for the distances, ``trimesh.proximity.closest_point``, is timed against the solver's
:class:`~rwsdk.embodiments.hand.surface.Surface` query on the same points.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from importlib.resources import files

import numpy as np

HANDS = ("allegro-right", "shadow-right", "inspire-right", "ability-right", "dex3-right")
TAKE = files("rwsdk") / "samples" / "taco_20231104_010" / "taco_20231104_010.npz"
MP = files("rwsdk") / "samples" / "mediapipe_right_hand" / "right_hand_keypoints.npy"


def best(fn, repeats: int) -> tuple[float, float, object]:
    """(best wall s, best CPU s, last result) of ``repeats`` calls."""
    wall, cpu, out = np.inf, np.inf, None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall, cpu = min(wall, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
    return wall, cpu, out


def signed(mesh, poses, points):
    import trimesh

    inv = np.linalg.inv(poses)
    local = (np.einsum("tij,tkj->tki", inv[:, :3, :3], points) + inv[:, None, :3, 3]).reshape(-1, 3)
    c, d, tri = trimesh.proximity.closest_point(mesh, local)
    side = np.einsum("ij,ij->i", local - c, mesh.face_normals[tri])
    return np.where(side < 0, -d, d).reshape(points.shape[:2])


def robot_gaps(emb, traj, obj, mesh):
    local = emb.points(np.asarray(traj.q))[:, emb.tip_indices]
    ee = np.asarray(traj.ee_poses)
    tips = np.einsum("tij,tkj->tki", ee[:, :3, :3], local) + ee[:, None, :3, 3]
    radii = np.array([emb.side_spec.points[i].radius for i in emb.tip_indices])
    return signed(mesh, obj.poses, tips) - radii


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--hands", nargs="+", default=list(HANDS))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    from rwsdk_hands import load_embodiment

    import rwsdk
    from rwsdk.embodiments.hand.contact import hysteresis
    from rwsdk.embodiments.hand.reflect import reflected
    from rwsdk.embodiments.hand.surface import Surface

    mp = rwsdk.load_demo(str(MP), reader="mediapipe")
    taco = reflected(rwsdk.load_demo(str(TAKE)))
    obj = taco.objects[0]
    mesh = obj.load_mesh()
    rows = []
    for name in args.hands:
        emb = load_embodiment(name)
        emb.retarget(mp, objective="vector")  # JIT warm-up
        emb.retarget(taco, objective="vector", contact=True)
        w_mp, c_mp, _ = best(lambda e=emb: e.retarget(mp, objective="vector"), args.repeats)
        w_pl, c_pl, plain = best(lambda e=emb: e.retarget(taco, objective="vector", contact=False), args.repeats)
        w_ct, c_ct, kept = best(lambda e=emb: e.retarget(taco, objective="vector", contact=True), args.repeats)
        sd = emb.side_spec
        human = taco.hands[0].keypoints[:, [sd.points[i].keypoint for i in emb.tip_indices]]
        mask = hysteresis(signed(mesh, obj.poses, human), np.ones(len(human), bool))
        g_pl, g_ct = robot_gaps(emb, plain, obj, mesh), robot_gaps(emb, kept, obj, mesh)
        m = kept.metadata["hand_metrics"]
        n_mp, n_t = len(mp.timestamps), len(taco.timestamps)
        rows.append(
            {
                "hand": name,
                "plain_621_ms_per_frame_wall": 1e3 * w_mp / n_mp,
                "plain_621_ms_per_frame_cpu": 1e3 * c_mp / n_mp,
                "plain_taco_ms_per_frame_wall": 1e3 * w_pl / n_t,
                "plain_taco_ms_per_frame_cpu": 1e3 * c_pl / n_t,
                "contact_taco_ms_per_frame_wall": 1e3 * w_ct / n_t,
                "contact_taco_ms_per_frame_cpu": 1e3 * c_ct / n_t,
                "contact_over_plain_cpu": c_ct / c_pl,
                "contact_frames": int(mask.any(axis=1).sum()),
                "contact_tips": int(mask.sum()),
                "plain_tip_surface_max_m": float(np.maximum(g_pl[mask], 0).max()),
                "plain_tip_surface_mean_m": float(np.maximum(g_pl[mask], 0).mean()),
                "plain_penetration_max_m": float(max(0.0, -g_pl.min())),
                "contact_tip_surface_max_m": float(np.maximum(g_ct[mask], 0).max()),
                "contact_tip_surface_mean_m": float(np.maximum(g_ct[mask], 0).mean()),
                "contact_penetration_max_m": float(max(0.0, -g_ct.min())),
                "palm_offset_mean_m": m["palm_offset_mean_m"],
                "palm_offset_max_m": m["palm_offset_max_m"],
                "fingertip_err_plain_mean_m": plain.metadata["hand_metrics"]["fingertip_err_mean_m"],
                "fingertip_err_contact_mean_m": m["fingertip_err_mean_m"],
            }
        )
    rng = np.random.default_rng(0)
    pts = mesh.sample(2000, seed=1) + rng.normal(0.0, 0.01, (2000, 3))
    surf = Surface.of(mesh)
    import trimesh

    _, c_s, _ = best(lambda: surf.query(pts), args.repeats)
    _, c_t, _ = best(lambda: trimesh.proximity.closest_point(mesh, pts), args.repeats)
    query = {"surface_us_per_point_cpu": 1e6 * c_s / len(pts), "trimesh_us_per_point_cpu": 1e6 * c_t / len(pts)}
    query["speedup_cpu"] = c_t / c_s
    print(
        f"{'hand':14s} {'621 plain':>9s} {'TACO plain':>10s} {'TACO contact':>12s} {'x':>5s}  "
        f"{'tip-surface max plain -> contact [mm]':>38s} {'penetration max [mm]':>22s} {'palm moved mean/max [mm]':>25s}"
    )
    for r in rows:
        print(
            f"{r['hand']:14s} {r['plain_621_ms_per_frame_cpu']:9.3f} {r['plain_taco_ms_per_frame_cpu']:10.3f} "
            f"{r['contact_taco_ms_per_frame_cpu']:12.3f} {r['contact_over_plain_cpu']:5.1f}  "
            f"{1e3 * r['plain_tip_surface_max_m']:18.2f} -> {1e3 * r['contact_tip_surface_max_m']:6.2f}          "
            f"{1e3 * r['plain_penetration_max_m']:8.2f} -> {1e3 * r['contact_penetration_max_m']:5.2f}   "
            f"{1e3 * r['palm_offset_mean_m']:10.1f} / {1e3 * r['palm_offset_max_m']:5.1f}"
        )
    print("(ms/frame: CPU time of this process, best of --repeats)")
    print(
        f"surface query: {query['surface_us_per_point_cpu']:.1f} us/point vs trimesh.proximity.closest_point "
        f"{query['trimesh_us_per_point_cpu']:.1f} us/point ({query['speedup_cpu']:.1f}x)"
    )
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"rows": rows, "surface_query": query}, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
