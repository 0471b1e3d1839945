"""numba kernels: FK, TCP Jacobian and residual of a :class:`~rwsdk.kinematics.chain.SerialChain`.

Pure scalar loops over small fixed-size arrays, compiled once (``cache=True`` keeps the machine code
between processes). Verified against Pinocchio in ``tests/test_kinematics.py``. Importing this
module imports numba; it is only imported by the built-in IK solver.
"""

from __future__ import annotations

import numpy as np

from rwsdk.errors import MissingDependencyError

try:
    from numba import njit
except ImportError as exc:  # pragma: no cover - numba is part of the robotics extra
    raise MissingDependencyError(module="numba", extra="robotics") from exc

from rwsdk.kinematics.rotation_kernels import pose_error


@njit(cache=True)
def fk_jac(q, placements, axes, types, q_index, tip, R_out, p_out, J_out, with_jac, scratch):
    """TCP rotation R_out (3,3) and position p_out (3,) for q (n,); J_out (6,n) [linear; angular] if with_jac.

    scratch: (2m + 7, 3) work array (joint origins, world axes, R, Rn, p), so no allocation per call.
    """
    m = types.shape[0]
    origins = scratch[:m]
    waxes = scratch[m : 2 * m]
    R = scratch[2 * m : 2 * m + 3]
    Rn = scratch[2 * m + 3 : 2 * m + 6]
    p = scratch[2 * m + 6]
    for i in range(3):
        p[i] = 0.0
        for j in range(3):
            R[i, j] = 1.0 if i == j else 0.0
    for k in range(m):
        P = placements[k]
        for i in range(3):
            p[i] += R[i, 0] * P[0, 3] + R[i, 1] * P[1, 3] + R[i, 2] * P[2, 3]
        for i in range(3):
            for j in range(3):
                Rn[i, j] = R[i, 0] * P[0, j] + R[i, 1] * P[1, j] + R[i, 2] * P[2, j]
        for i in range(3):
            for j in range(3):
                R[i, j] = Rn[i, j]
        ax, ay, az = axes[k, 0], axes[k, 1], axes[k, 2]
        for i in range(3):
            waxes[k, i] = R[i, 0] * ax + R[i, 1] * ay + R[i, 2] * az
            origins[k, i] = p[i]
        th = q[q_index[k]]
        if types[k] == 0:
            c = np.cos(th)
            s = np.sin(th)
            v = 1.0 - c
            # Rodrigues rotation about the local axis
            r00 = c + ax * ax * v
            r01 = ax * ay * v - az * s
            r02 = ax * az * v + ay * s
            r10 = ay * ax * v + az * s
            r11 = c + ay * ay * v
            r12 = ay * az * v - ax * s
            r20 = az * ax * v - ay * s
            r21 = az * ay * v + ax * s
            r22 = c + az * az * v
            for i in range(3):
                a0, a1, a2 = R[i, 0], R[i, 1], R[i, 2]
                Rn[i, 0] = a0 * r00 + a1 * r10 + a2 * r20
                Rn[i, 1] = a0 * r01 + a1 * r11 + a2 * r21
                Rn[i, 2] = a0 * r02 + a1 * r12 + a2 * r22
            for i in range(3):
                for j in range(3):
                    R[i, j] = Rn[i, j]
        else:
            for i in range(3):
                p[i] += waxes[k, i] * th
    for i in range(3):
        p_out[i] = p[i] + R[i, 0] * tip[0, 3] + R[i, 1] * tip[1, 3] + R[i, 2] * tip[2, 3]
        for j in range(3):
            R_out[i, j] = R[i, 0] * tip[0, j] + R[i, 1] * tip[1, j] + R[i, 2] * tip[2, j]
    if with_jac:
        J_out[:, :] = 0.0
        for k in range(m):
            col = q_index[k]
            a = waxes[k]
            if types[k] == 0:
                dx = p_out[0] - origins[k, 0]
                dy = p_out[1] - origins[k, 1]
                dz = p_out[2] - origins[k, 2]
                J_out[0, col] += a[1] * dz - a[2] * dy
                J_out[1, col] += a[2] * dx - a[0] * dz
                J_out[2, col] += a[0] * dy - a[1] * dx
                J_out[3, col] += a[0]
                J_out[4, col] += a[1]
                J_out[5, col] += a[2]
            else:
                J_out[0, col] += a[0]
                J_out[1, col] += a[1]
                J_out[2, col] += a[2]


def scratch_for(chain) -> np.ndarray:
    """The (2m + 7, 3) work array fk_jac needs for ``chain``."""
    return np.empty((2 * len(chain.types) + 7, 3))


def fk_numba(chain, q: np.ndarray) -> np.ndarray:
    """(4, 4) TCP pose from the numba kernel (for tests)."""
    R, p, J = np.empty((3, 3)), np.empty(3), np.empty((6, chain.nq))
    c = chain
    fk_jac(np.asarray(q, float), c.placements, c.axes, c.types, c.q_index, c.tip, R, p, J, False, scratch_for(c))
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def jacobian_numba(chain, q: np.ndarray) -> np.ndarray:
    """(6, n) TCP Jacobian from the numba kernel (for tests)."""
    R, p, J = np.empty((3, 3)), np.empty(3), np.empty((6, chain.nq))
    c = chain
    fk_jac(np.asarray(q, float), c.placements, c.axes, c.types, c.q_index, c.tip, R, p, J, True, scratch_for(c))
    return J


@njit(cache=True)
def _residual(q, placements, axes, types, q_index, tip, target, scratch):
    R, p, e, J = np.empty((3, 3)), np.empty(3), np.empty(6), np.empty((6, 1))
    fk_jac(q, placements, axes, types, q_index, tip, R, p, J, False, scratch)
    ang = pose_error(R, p, target, e)
    return np.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]), ang


class ChainResidual:
    """TCP position error [m] and geodesic orientation error [rad] of q against a target, from the
    compiled chain (a few microseconds; used by the differential-IK frame loop)."""

    def __init__(self, chain) -> None:
        self.c = chain
        self.scratch = scratch_for(chain)

    def __call__(self, q: np.ndarray, target: np.ndarray) -> tuple[float, float]:
        c = self.c
        return _residual(
            np.asarray(q, float), c.placements, c.axes, c.types, c.q_index, c.tip, np.asarray(target, float), self.scratch
        )
