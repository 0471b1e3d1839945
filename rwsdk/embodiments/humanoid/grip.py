"""Fingers that close on a carried object: the ``[hands]`` finger joints during hand-object contact.

The fingers close in the body solve itself (:mod:`rwsdk.embodiments.humanoid.pipeline`, ``free_joints``): on the
frames a hand is in contact its finger joints move within their limits (and velocity limits), its fingertip
spheres (``[[<side>.points]]`` tips of the hand spec) are pulled onto the object's surface (the solver's ``grip``
rows, weak against the palm's ``contact``) and every spec point's sphere is kept out of the object (the
``penetration`` rows); out of contact they go back to the standing posture within their velocity limits.
:func:`close_fingers` writes those fingers into the returned trajectory on the contact frames and, out of contact,
brings the fingers back to the hand retargeting's (or the standing) posture within their URDF velocity limit x dt
per frame, so after a contact the hand opens again over a few frames. The body joints, so every body metric, are
unchanged. (A finger-only Gauss-Newton after the body solve was measured first: on OMOMO it brought the fingertips
to 1.5-1.8 mm of the box but pushed finger points 4.7-7.4 mm into it, with the body fixed; closing in the solve
keeps them within 4.9 mm, docs/embodiments/humanoids.md.)
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.humanoid.interaction import SIDES, ObjectInteraction
from rwsdk.embodiments.humanoid.model import HumanoidModel


def _hull(planes: NDArray[np.float64], R: NDArray, p: NDArray, x: NDArray) -> NDArray[np.float64]:
    """Signed convex-hull distances (N,) of world points x (N, 3): the largest plane distance (exact inside and
    against a face)."""
    local = (x - p) @ R
    return (local @ planes[:, :3].T - planes[:, 3]).max(axis=1)


def _points(hm: HumanoidModel, q: NDArray, frames: list[int], offsets: NDArray) -> NDArray[np.float64]:
    """World positions (N, 3) of the points (frame, offset in it) at configuration ``q``."""
    import pinocchio as pin

    pin.framesForwardKinematics(hm.model, hm.data, q)
    return np.array([hm.data.oMf[f].act(off) for f, off in zip(frames, offsets, strict=True)])


def close_fingers(
    hm: HumanoidModel,
    qs: NDArray[np.float64],
    hands: dict[str, Any],
    interactions: tuple[ObjectInteraction, ...],
    timestamps: NDArray[np.float64],
    start: NDArray[np.float64],
) -> tuple[NDArray[np.float64], dict[str, dict[str, Any]]]:
    """Pinocchio configurations ``qs`` (T, nq) with each ``hands`` side's finger joints as the body solve closed them
    on the objects it touches.

    Args:
        qs: the trajectory's configurations with the fingers as the hand retargeting (or the standing posture) has
            them: the open hand, and the posture the fingers return to after a contact.
        hands: ``{side: HandColumns}`` (:func:`rwsdk.embodiments.humanoid.hands.resolve_hands`).
        interactions: the solve's objects (the first one a hand touches on a frame is the one it closed on).
        start: (T, nq) the body solve's configurations, whose finger joints closed on the object in the solve: the
            fingers returned on the contact frames (within the velocity window of the previous frame's).

    Returns:
        The new configurations and per side ``{"frames", "tip_gap_mean_m", "tip_gap_open_mean_m",
        "points_penetration_max_m", "points_penetration_open_max_m", "tip_gap_solve_mean_m",
        "points_penetration_solve_max_m"}``: the contact frames, the mean |hull distance - radius| of the fingertip
        spheres on them as returned and with the open hand (``qs``), the deepest spec-point sphere inside the object
        as returned and open, and both as the body solve left them (``start``: they differ from the returned ones
        only where the velocity window clipped the fingers).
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
        gaps: dict[str, list[float]] = {"returned": [], "open": [], "solve": []}
        deepest = {"returned": 0.0, "open": 0.0, "solve": 0.0}
        for t in range(len(qs)):
            prev = qs[t, 7 + cols] if t == 0 else out[t - 1, 7 + cols]
            box_lo = np.maximum(lo, prev - vel * dt[t]) if t else lo
            box_hi = np.minimum(hi, prev + vel * dt[t]) if t else hi
            obj = next((o for o in used if o.contact[s, t]), None)
            if obj is None:  # back towards the fingers as they were, within the velocity limit
                out[t, 7 + cols] = np.clip(qs[t, 7 + cols], box_lo, box_hi)
                continue
            out[t, 7 + cols] = np.clip(start[t, 7 + cols], box_lo, box_hi)
            planes, R, p = obj.geometry.planes, obj.poses[t, :3, :3], obj.poses[t, :3, 3]
            for key, q in (("returned", out[t]), ("open", qs[t]), ("solve", start[t])):
                gap = _hull(planes, R, p, _points(hm, q, frames, offsets)) - radii
                gaps[key].append(float(np.abs(gap)[tips].mean()))
                deepest[key] = max(deepest[key], float(-gap.min()))
        report[side] = {
            "frames": len(gaps["returned"]),
            "tip_gap_mean_m": float(np.mean(gaps["returned"])) if gaps["returned"] else None,
            "tip_gap_open_mean_m": float(np.mean(gaps["open"])) if gaps["open"] else None,
            "points_penetration_max_m": max(0.0, deepest["returned"]),
            "points_penetration_open_max_m": max(0.0, deepest["open"]),
            "tip_gap_solve_mean_m": float(np.mean(gaps["solve"])) if gaps["solve"] else None,
            "points_penetration_solve_max_m": max(0.0, deepest["solve"]),
        }
    return out, report
