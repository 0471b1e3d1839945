"""Fingers that close on a carried object: the ``[hands]`` finger joints during hand-object contact.

After the body solve (the hands' contact spheres on the object, :mod:`rwsdk.embodiments.humanoid.interaction`)
and the finger columns from the hand retargeting (or the standing posture, :mod:`rwsdk.embodiments.humanoid.hands`),
each side with a hand embodiment is closed on the object on the frames its human hand touches it: with the body
joints fixed, a damped Gauss-Newton over that hand's finger joints pulls every fingertip sphere of the hand spec
(``[[<side>.points]]`` tips: frame, offset, radius) onto the object's surface and keeps every spec point's sphere
out of it. The distance is the object's convex hull's (the largest plane distance: exact inside and against a face).
The previous frame's fingers are the smoothness reference and the finger joints move at most their URDF velocity
limit x dt per frame, so the hand closes over a few frames when the contact starts and opens again after it ends
(back to the hand retargeting's, or the standing, posture). The body joints, so every body metric, are unchanged.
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
    iterations: int = 20,
    smooth: float = 0.05,
    inside: float = 5.0,
    damping: float = 1e-4,
) -> tuple[NDArray[np.float64], dict[str, dict[str, Any]]]:
    """Pinocchio configurations ``qs`` (T, nq) with each ``hands`` side's finger joints closed on the objects it touches.

    Args:
        hands: ``{side: HandColumns}`` (:func:`rwsdk.embodiments.humanoid.hands.resolve_hands`).
        interactions: the solve's objects (the first one a hand touches on a frame is the one it closes on).
        smooth: weight [m/rad] of the step from the previous frame's fingers; inside: weight of a sphere inside the
            object against a fingertip's pull onto it (1); damping: Levenberg-Marquardt damping.

    Returns:
        The new configurations and per side ``{"frames", "tip_gap_mean_m", "tip_gap_open_mean_m",
        "points_penetration_max_m", "points_penetration_open_max_m"}``: the contact frames, the mean |hull distance -
        radius| of the fingertip spheres on them with the fingers closed and as they were, the deepest spec-point
        sphere inside the object closed and as they were (a finger base the body solve put inside stays there).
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
        gaps, gaps_open, deepest, deepest_open, n = [], [], 0.0, 0.0, 0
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
            q[7 + cols] = np.clip(prev, box_lo, box_hi)
            x, _ = _points(hm, qs[t], frames, offsets, cols)  # the fingers as they were
            d0, _ = _hull(planes, R, p, x)
            gaps_open.append(np.abs(d0 - radii)[tips].mean())
            deepest_open = max(deepest_open, float(-(d0 - radii).min()))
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
        }
    return out, report
