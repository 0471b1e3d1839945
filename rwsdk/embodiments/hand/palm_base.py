"""A movable palm for contact-aware retargeting: 6 extra coordinates that displace the whole hand in its palm frame.

With an object mesh, the human's fingertips on the surface can lie outside what the robot's fingers reach from the
human's wrist (another hand size, other finger lengths). The solver may then move the palm a bounded amount:
the base coordinates ``qb = (tx, ty, tz, a, b, c)`` map every robot point ``p`` (palm frame) to::

    p' = center + t + Rx(a) Ry(b) Rz(c) (p - center)

``center`` is the hand's wrist point (the spec's ``wrist_xyz``): the rotations turn the hand about the wrist, where
an arm holds it. The three rotations are a chain of revolute joints about fixed axes, so the Jacobian is exact.
Every term of the cost sees the displaced points; the residual terms that anchor a point to the human's (the
wrist -> tip targets) then pull the palm back, and :func:`base_cost` adds ``wb_i qb_i^2 + wt_i (qb_i - qb_prev_i)^2``.
The retargeted palm pose is ``palm @ base_matrix(qb)`` (``RobotTrajectory.ee_poses``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

NB = 6  # base coordinates: translation (3) [m], then rotations about x, y, z [rad]


@njit(cache=True)
def _rot(axis, angle):
    c, s = np.cos(angle), np.sin(angle)
    R = np.eye(3)
    i, j = (axis + 1) % 3, (axis + 2) % 3
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


@njit(cache=True)
def base_rotations(qb):
    """Rx(a), Rx(a) Ry(b), Rx(a) Ry(b) Rz(c) for ``qb`` (6,)."""
    R1 = _rot(0, qb[3])
    R2 = R1 @ _rot(1, qb[4])
    return R1, R2, R2 @ _rot(2, qb[5])


@njit(cache=True)
def apply_base(pts, qb, center):
    """Points (P, 3) displaced by the base ``qb`` (6,) about ``center`` (3,)."""
    _, _, R = base_rotations(qb)
    out = np.empty_like(pts)
    for i in range(pts.shape[0]):
        for r in range(3):
            acc = center[r] + qb[r]
            for c in range(3):
                acc += R[r, c] * (pts[i, c] - center[c])
            out[i, r] = acc
    return out


@njit(cache=True)
def apply_base_jacobian(pts, jac, qb, center):
    """Displaced points (P, 3) and their Jacobians (P, 3, n + 6): fingers (rotated) then the base columns."""
    R1, R2, R = base_rotations(qb)
    P, _, n = jac.shape
    out = apply_base(pts, qb, center)
    J = np.zeros((P, 3, n + 6))
    ax = np.empty((3, 3))  # world axes of the three rotations: Rx ex, Rx ey, Rx Ry ez
    for r in range(3):
        ax[0, r] = 1.0 if r == 0 else 0.0
        ax[1, r] = R1[r, 1]
        ax[2, r] = R2[r, 2]
    for i in range(P):
        for r in range(3):
            for c in range(n):
                J[i, r, c] = R[r, 0] * jac[i, 0, c] + R[r, 1] * jac[i, 1, c] + R[r, 2] * jac[i, 2, c]
            J[i, r, n + r] = 1.0
        v0, v1, v2 = out[i, 0] - center[0] - qb[0], out[i, 1] - center[1] - qb[1], out[i, 2] - center[2] - qb[2]
        for k in range(3):  # d p' / d angle_k = axis_k x (p' - center - t)
            a0, a1, a2 = ax[k, 0], ax[k, 1], ax[k, 2]
            J[i, 0, n + 3 + k] = a1 * v2 - a2 * v1
            J[i, 1, n + 3 + k] = a2 * v0 - a0 * v2
            J[i, 2, n + 3 + k] = a0 * v1 - a1 * v0
    return out, J


@njit(cache=True)
def base_cost(q, q_prev, n, wb, wt):
    """sum_i wb_i qb_i^2 + wt_i (qb_i - qb_prev_i)^2 over the base coordinates q[n:]."""
    c = 0.0
    for i in range(q.shape[0] - n):
        d, dp = q[n + i], q[n + i] - q_prev[n + i]
        c += wb[i] * d * d + wt[i] * dp * dp
    return c


@njit(cache=True)
def add_base_normal(H, g, q, q_prev, n, wb, wt):
    """The base terms' Gauss-Newton contribution (in place; ``g`` is the cost gradient side)."""
    for i in range(q.shape[0] - n):
        k = n + i
        H[k, k] += wb[i] + wt[i]
        g[k] += wb[i] * q[k] + wt[i] * (q[k] - q_prev[k])


def base_matrix(qb: np.ndarray, center: np.ndarray) -> np.ndarray:
    """(4, 4) the base displacement of ``qb`` (6,) as a palm-frame transform: p' = M @ p."""
    R = base_rotations(np.ascontiguousarray(qb, dtype=float))[2]
    M = np.eye(4)
    M[:3, :3] = R
    M[:3, 3] = center + qb[:3] - R @ center
    return M


@dataclass(frozen=True)
class PalmFreedom:
    """How far contact-aware retargeting may move the palm (module docstring).

    Attributes:
        translation: [m] bound of each base translation (|t_i| <= translation).
        rotation: [rad] bound of each base rotation angle.
        weight_t: [1/m^2] posture weight of the translation (relative to 1/m^2 of a tip residual of weight 1).
        weight_r: [1/rad^2] posture weight of the rotations.
        temporal_t, temporal_r: the same for the frame-to-frame change (smooth palm motion).
    """

    translation: float = 0.04
    rotation: float = 0.35
    weight_t: float = 1.0
    weight_r: float = 0.01
    temporal_t: float = 10.0
    temporal_r: float = 0.1

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(lower (6,), upper (6,), posture weights (6,), temporal weights (6,))."""
        hi = np.array([self.translation] * 3 + [self.rotation] * 3, dtype=float)
        wb = np.array([self.weight_t] * 3 + [self.weight_r] * 3, dtype=float)
        wt = np.array([self.temporal_t] * 3 + [self.temporal_r] * 3, dtype=float)
        return -hi, hi, wb, wt
