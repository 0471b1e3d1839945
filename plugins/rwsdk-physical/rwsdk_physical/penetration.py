"""Per-frame penetration removal: wrist translation first, then rotation about the wrist.

Each stage is a small sequential quadratic programme. At the current hand placement every sphere
near an object gives a linearised constraint ``g_i + J_i (x - x_cur) + s_i >= margin`` (``g_i`` its
clearance [m], ``J_i`` the clearance's derivative in the stage's variable ``x``, ``s_i >= 0`` a slack
paid ``slack_weight`` so that contradictory constraints, e.g. a pinch, stay solvable) and the cost is

    closeness * |x|^2 + temporal * |x - x_prev|^2 + slack_weight * |s|^2

with ``x_prev`` the previous frame's solution (the temporal term: no jumps between frames). The
translation stage uses ``x = delta`` [m] (``J_i = n_i``); the rotation stage ``x = omega`` [rad], a
rotation vector about the (translated) wrist (``J_i = (c_i - w) x n_i``) and sees only what the
translation left. Solved with DAQP (through ``qpsolvers``), re-linearised until the deepest
penetration is under ``margin`` or ``iterations`` is reached; the translation is then shortened
along its direction as far as the hand stays clear (linearised corners overshoot).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

Evaluate = Callable[[NDArray[np.float64], NDArray[np.float64]], tuple[NDArray, NDArray, NDArray]]
"""(delta (3,), omega (3,)) -> clearance (S,), normals (S, 3), sphere centres (S, 3) of the moved hand."""


@dataclass(frozen=True)
class StageWeights:
    """Weights of one frame's programme (see the module docstring); ``rotation_scale`` [m] turns
    radians into metres for the rotation stage's closeness / temporal terms (about a hand's length)."""

    closeness: float = 1.0
    temporal: float = 0.25
    slack: float = 1e4
    margin: float = 2e-4
    reach: float = 0.02
    iterations: int = 6
    max_translation: float = 0.05
    max_rotation: float = 0.5
    rotation_scale: float = 0.1


def rigid_motion(wrist: NDArray[np.float64], delta: NDArray[np.float64], omega: NDArray[np.float64]) -> NDArray[np.float64]:
    """(4, 4) motion p -> R(omega) (p - wrist) + wrist + delta (rotation about the wrist, then translation)."""
    A = np.eye(4)
    R = Rotation.from_rotvec(omega).as_matrix()
    A[:3, :3] = R
    A[:3, 3] = wrist + delta - R @ wrist
    return A


def _qp_step(
    g: NDArray, J: NDArray, x_cur: NDArray, x_prev: NDArray, w: StageWeights, scale: float, bound: float
) -> NDArray[np.float64]:
    from qpsolvers import solve_qp

    m = len(g)
    P = np.zeros((3 + m, 3 + m))
    P[:3, :3] = 2.0 * (w.closeness + w.temporal) * scale**2 * np.eye(3)
    P[3:, 3:] = 2.0 * w.slack * np.eye(m)
    q = np.zeros(3 + m)
    q[:3] = -2.0 * w.temporal * scale**2 * x_prev
    # g + J (x - x_cur) + s >= margin   <=>   -J x - s <= g - J x_cur - margin
    G = np.hstack([-J, -np.eye(m)])
    h = g - J @ x_cur - w.margin
    lb = np.concatenate([np.full(3, -bound), np.zeros(m)])
    ub = np.concatenate([np.full(3, bound), np.full(m, np.inf)])
    x = solve_qp(P, q, G, h, lb=lb, ub=ub, solver="daqp")
    if x is None:  # DAQP reports no solution: keep the current placement (the report shows what is left)
        return x_cur
    return np.asarray(x[:3], dtype=float)


def resolve_frame(
    evaluate: Evaluate, wrist: NDArray[np.float64], prev: tuple[NDArray, NDArray], w: StageWeights
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Translation then rotation that remove one frame's penetration.

    Args:
        evaluate: clearance of the hand moved by (delta, omega), see :data:`Evaluate`.
        wrist: (3,) [m] wrist keypoint before the motion (the rotation centre, moved by delta).
        prev: the previous frame's (delta [m], omega [rad]), zeros when it was left alone.

    Returns:
        delta (3,) [m] and omega (3,) [rad] of :func:`rigid_motion`.
    """
    delta, omega = np.zeros(3), np.zeros(3)
    for stage in ("translation", "rotation"):
        for _ in range(w.iterations):
            g, n, c = evaluate(delta, omega)
            if len(g) == 0 or g.min() >= -w.margin * 0.5:
                break
            act = g < w.reach
            if stage == "translation":
                delta = _qp_step(g[act], n[act], delta, prev[0], w, 1.0, w.max_translation)
            else:
                J = np.cross(c[act] - (wrist + delta), n[act])
                omega = _qp_step(g[act], J, omega, prev[1], w, w.rotation_scale, w.max_rotation)
        if stage == "translation":
            delta = _shorten(lambda a, d=delta, o=omega: evaluate(a * d, o)[0], w.margin) * delta
    return delta, omega


def _shorten(clearance: Callable[[float], NDArray], margin: float, steps: int = 12) -> float:
    """Smallest a in [0, 1] (bisection) with the hand at ``a`` times the step still clear to ``margin / 2``:
    the linearised constraints of curved or cornered surfaces overshoot, this takes the excess back."""
    if clearance(1.0).min() < -margin * 0.5:
        return 1.0
    lo, hi = 0.0, 1.0
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if clearance(mid).min() >= -margin * 0.5 else (mid, hi)
    return hi
