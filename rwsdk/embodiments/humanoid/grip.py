"""Fingers that close on a carried object: the ``[hands]`` finger joints during hand-object contact.

The fingers close in the body solve itself (:mod:`rwsdk.embodiments.humanoid.pipeline`, ``free_joints``): on the
frames a hand is in contact its finger joints move within their limits (and velocity limits), its fingertip
spheres (``[[<side>.points]]`` tips of the hand spec) are pulled onto the object's surface (the solver's ``grip``
rows, weak against the palm's ``contact``) and every spec point's sphere is kept out of the object (the
``penetration`` rows); out of contact they go back to the standing posture within their velocity limits.
:func:`close_fingers` then writes those fingers into the returned trajectory on the contact frames (``start``:
the body solve's configurations) and, with no ``start``, closes them itself: with the body joints fixed, a damped
Gauss-Newton over the finger joints pulls the fingertip spheres onto the object's convex hull (the largest plane
distance: exact inside and against a face) and keeps every spec point's sphere out of it. The previous frame's
fingers are the smoothness reference and the finger joints move at most their URDF velocity limit x dt per
frame, so after a contact the hand opens again over a few frames (back to the hand retargeting's, or the
standing, posture). The body joints, so every body metric, are unchanged.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.humanoid.interaction import SIDES, ObjectInteraction
from rwsdk.embodiments.humanoid.model import HumanoidModel


def _hull(planes: NDArray[np.float64], R: NDArray, p: NDArray, x: NDArray) -> tuple[NDArray, NDArray]:
    """Signed hull distances (N,) of world points x (N, 3) and their world gradients (N, 3)."""
    local = (x - p) @ R
    d = local @ planes[:, :3].T - planes[:, 3]
    k = d.argmax(axis=1)
    return d[np.arange(len(x)), k], planes[k, :3] @ R.T


def _points(hm: HumanoidModel, q: NDArray, frames: list[int], offsets: NDArray, cols: NDArray) -> tuple[NDArray, NDArray]:
    """World positions (N, 3) of the points and their Jacobians (N, 3, len(cols)) w.r.t. the finger joints."""
    import pinocchio as pin

    pin.computeJointJacobians(hm.model, hm.data, q)
    pin.updateFramePlacements(hm.model, hm.data)
    x, J = np.empty((len(frames), 3)), np.empty((len(frames), 3, len(cols)))
    for i, (f, off) in enumerate(zip(frames, offsets, strict=True)):
        M = hm.data.oMf[f]
        r = M.rotation @ off
        x[i] = M.translation + r
        Jf = pin.getFrameJacobian(hm.model, hm.data, f, pin.LOCAL_WORLD_ALIGNED)[:, 6 + cols]
        J[i] = Jf[:3] - np.cross(r, Jf[3:].T).T  # v + w x r
    return x, J


def close_fingers(
    hm: HumanoidModel,
    qs: NDArray[np.float64],
    hands: dict[str, Any],
    interactions: tuple[ObjectInteraction, ...],
    timestamps: NDArray[np.float64],
    *,
    start: NDArray[np.float64] | None = None,
    iterations: int = 20,
    smooth: float = 0.05,
    inside: float = 5.0,
    damping: float = 1e-4,
) -> tuple[NDArray[np.float64], dict[str, dict[str, Any]]]:
    """Pinocchio configurations ``qs`` (T, nq) with each ``hands`` side's finger joints closed on the objects it touches.

    Args:
        hands: ``{side: HandColumns}`` (:func:`rwsdk.embodiments.humanoid.hands.resolve_hands`).
        interactions: the solve's objects (the first one a hand touches on a frame is the one it closes on).
        start: (T, nq) the body solve's configurations, whose finger joints closed on the object in the solve (free on
            the contact frames, fingertips pulled onto the surface): the start on contact frames (None: the previous
            frame's fingers); with ``iterations=0`` they are the result there (within the velocity window).
        smooth: weight [m/rad] of the step from the previous frame's fingers; inside: weight of a sphere inside the
            object against a fingertip's pull onto it (1); damping: Levenberg-Marquardt damping.

    Returns:
        The new configurations and per side ``{"frames", "tip_gap_mean_m", "tip_gap_open_mean_m",
        "points_penetration_max_m", "points_penetration_open_max_m", "tip_gap_solve_mean_m",
        "points_penetration_solve_max_m"}``: the contact frames, the mean |hull distance - radius| of the fingertip
        spheres on them with the fingers closed and as they were (``qs``), the deepest spec-point sphere inside the
        object closed and as they were (a finger base the body solve put inside stays there), and both as the body
        solve left them (``start``; None without it).
    """
    used = [o for o in interactions if o.geometry is not None]
    out = qs.copy()
    report: dict[str, dict[str, Any]] = {}
    if not used:
        return out, report
    dt = np.diff(timestamps, prepend=timestamps[0])
    for side, hc in hands.items():
        s = SIDES.index(side)
        pts = hc.embodiment.side_spec.points
        frames = [hm.model.getFrameId(p.frame) for p in pts]
        offsets = np.array([p.xyz for p in pts], float)
        radii = np.array([p.radius for p in pts], float)
        tips = np.array([p.is_tip for p in pts])
        cols = np.asarray(hc.columns, np.int64)
        lo, hi, vel = hm.lower[cols], hm.upper[cols], hm.velocity[cols]
        gaps, gaps_open, gaps_solve, deepest, deepest_open, deepest_solve, n = [], [], [], 0.0, 0.0, 0.0, 0
        for t in range(len(qs)):
            source = qs[t, 7 + cols]
            prev = source if t == 0 else out[t - 1, 7 + cols]
            box_lo = np.maximum(lo, prev - vel * dt[t]) if t else lo
            box_hi = np.minimum(hi, prev + vel * dt[t]) if t else hi
            obj = next((o for o in used if o.contact[s, t]), None)
            if obj is None:  # back towards the fingers as they were, within the velocity limit
                out[t, 7 + cols] = np.clip(source, box_lo, box_hi)
                continue
            planes, R, p = obj.geometry.planes, obj.poses[t, :3, :3], obj.poses[t, :3, 3]
            q = out[t].copy()
            q[7 + cols] = np.clip(prev if start is None else start[t, 7 + cols], box_lo, box_hi)
            x, _ = _points(hm, qs[t], frames, offsets, cols)  # the fingers as they were
            d0, _ = _hull(planes, R, p, x)
            gaps_open.append(np.abs(d0 - radii)[tips].mean())
            deepest_open = max(deepest_open, float(-(d0 - radii).min()))
            if start is not None:
                x, _ = _points(hm, start[t], frames, offsets, cols)  # as the body solve closed them
                d0, _ = _hull(planes, R, p, x)
                gaps_solve.append(np.abs(d0 - radii)[tips].mean())
                deepest_solve = max(deepest_solve, float(-(d0 - radii).min()))
            for _ in range(iterations):
                x, J = _points(hm, q, frames, offsets, cols)
                d, g = _hull(planes, R, p, x)
                gap = d - radii
                rows = tips | (gap < 0.0)  # the tips onto the surface; every other point only out of it
                wr = np.where(gap[rows] < 0.0, inside, 1.0)
                e = np.r_[wr * gap[rows], smooth * (q[7 + cols] - prev)]
                A = np.vstack([wr[:, None] * np.einsum("nk,nkj->nj", g[rows], J[rows]), smooth * np.eye(len(cols))])
                H = A.T @ A + (damping + e @ e) * np.eye(len(cols))
                step = np.linalg.solve(H, -(A.T @ e))
                new = np.clip(q[7 + cols] + step, box_lo, box_hi)
                moved = np.abs(new - q[7 + cols]).max()
                q[7 + cols] = new
                if moved < 1e-6:
                    break
            x, _ = _points(hm, q, frames, offsets, cols)
            d, _ = _hull(planes, R, p, x)
            gaps.append(np.abs(d - radii)[tips].mean())
            deepest = max(deepest, float(-(d - radii).min()))
            out[t, 7 + cols] = q[7 + cols]
            n += 1
        report[side] = {
            "frames": n,
            "tip_gap_mean_m": float(np.mean(gaps)) if gaps else None,
            "tip_gap_open_mean_m": float(np.mean(gaps_open)) if gaps_open else None,
            "points_penetration_max_m": max(0.0, deepest),
            "points_penetration_open_max_m": max(0.0, deepest_open),
            "tip_gap_solve_mean_m": float(np.mean(gaps_solve)) if gaps_solve else None,
            "points_penetration_solve_max_m": max(0.0, deepest_solve) if start is not None else None,
        }
    return out, report
