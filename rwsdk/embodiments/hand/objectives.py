"""Retargeting objectives as residual terms ``p_a(q) - p_b(q) - target`` over the spec's robot points.

Human keypoints arrive in the wrist frame (T, 21, 3) [m]; a human point h maps to the robot palm
frame as ``T_palm_wrist @ (scaling * h)``. Point index -1 in ``pb`` is the fixed origin (palm frame).

- ``position``: fingertips (weight 1) and the intermediate points (``intermediate_weight``).
- ``vector``: wrist -> fingertip vectors and thumb-tip -> fingertip vectors, scaled.
- ``dexpilot``: wrist -> tip plus every tip -> tip vector; when the human thumb and a finger pinch
  (distance below ``pinch_threshold``) the thumb -> finger target shrinks to contact (sum of the
  tip radii) with weight ``pinch_weight``, and finger pairs that both pinch are kept apart.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.hand.spec import SideSpec
from rwsdk.errors import ValidationError

OBJECTIVES = ("position", "vector", "dexpilot")


@dataclass(frozen=True)
class Terms:
    """Residual terms: pa, pb (K,) point indices; targets (T, K, 3) [m] palm frame; weights (T, K)."""

    pa: NDArray[np.int64]
    pb: NDArray[np.int64]
    targets: NDArray[np.float64]
    weights: NDArray[np.float64]

    def astuple(self) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        return self.pa, self.pb, self.targets, self.weights


def human_in_palm(side: SideSpec, local: NDArray[np.float64], scaling: float) -> NDArray[np.float64]:
    """(T, 21, 3) wrist-frame keypoints -> robot palm frame after scaling [m]."""
    R, p = side.wrist[:3, :3], side.wrist[:3, 3]
    return scaling * np.einsum("ij,tkj->tki", R, local) + p


def build_terms(
    side: SideSpec,
    local: NDArray[np.float64],
    scaling: float,
    objective: str,
    *,
    intermediate_weight: float = 0.0,
    pinch_threshold: float = 0.025,
    pinch_weight: float = 20.0,
    finger_pair_weight: float = 0.5,
) -> Terms:
    """Residual terms of ``objective`` for wrist-frame keypoints ``local`` (T, 21, 3) [m].

    Raises:
        ValidationError: unknown objective.
    """
    if objective not in OBJECTIVES:
        raise ValidationError("objective", f"one of {', '.join(OBJECTIVES)}", repr(objective))
    h = human_in_palm(side, local, scaling)  # (T, 21, 3)
    tips = [i for i, p in enumerate(side.points) if p.is_tip]
    thumb = next(i for i in tips if side.points[i].finger == "thumb")
    others = [i for i in tips if i != thumb]
    T = len(h)
    pa: list[int] = []
    pb: list[int] = []
    tg: list[NDArray[np.float64]] = []
    wt: list[NDArray[np.float64]] = []

    def add(a: int, b: int, target: NDArray[np.float64], weight: NDArray[np.float64] | float) -> None:
        pa.append(a)
        pb.append(b)
        tg.append(target)
        wt.append(np.broadcast_to(np.asarray(weight, dtype=float), (T,)))

    kp = [p.keypoint for p in side.points]
    if objective == "position":
        for i, p in enumerate(side.points):
            w = 1.0 if p.is_tip else intermediate_weight
            if w > 0:
                add(i, -1, h[:, kp[i]], w)
    else:
        for i in tips:
            add(i, -1, h[:, kp[i]], 1.0)  # wrist -> tip (the wrist point is fixed in the palm)
        for i in others:
            v = h[:, kp[i]] - h[:, kp[thumb]]
            if objective == "vector":
                add(i, thumb, v, 1.0)
                continue
            d_h = np.linalg.norm(local[:, kp[i]] - local[:, kp[thumb]], axis=1)
            pinch = d_h < pinch_threshold
            contact = side.points[i].radius + side.points[thumb].radius
            shrunk = v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-9) * contact
            add(i, thumb, np.where(pinch[:, None], shrunk, v), np.where(pinch, pinch_weight, 1.0))
        if objective == "dexpilot":
            for x, i in enumerate(others):
                for j in others[x + 1 :]:
                    add(j, i, h[:, kp[j]] - h[:, kp[i]], finger_pair_weight)
    return Terms(
        np.array(pa, dtype=np.int64),
        np.array(pb, dtype=np.int64),
        np.ascontiguousarray(np.stack(tg, axis=1)),
        np.stack(wt, axis=1).copy(),
    )


def penetration_pairs(side: SideSpec) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
    """Point pairs on different fingers and their minimum distance (sum of sphere radii) [m]."""
    ca, cb, cd = [], [], []
    for i, p in enumerate(side.points):
        for j in range(i + 1, len(side.points)):
            q = side.points[j]
            if p.finger != q.finger:
                ca.append(i)
                cb.append(j)
                cd.append(p.radius + q.radius)
    return np.array(ca, dtype=np.int64), np.array(cb, dtype=np.int64), np.array(cd, dtype=float)
