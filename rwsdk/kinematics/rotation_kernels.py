"""Compiled (numba) twin of :mod:`rwsdk.conventions`: SO(3) maps, quaternions and the pose error, for kernels.

One copy of each rotation helper every kernel uses (:mod:`rwsdk.kinematics.chain_kernels`,
:mod:`rwsdk.ik.builtin_kernels`, :mod:`rwsdk.embodiments.humanoid.kernels`). Scalars and (3,) / (3, 3) arrays, no
batching. The quaternions here are scalar-last ``(x, y, z, w)``, the order of Pinocchio's free-flyer configuration
that the humanoid kernels read; the names say so. The numpy side (scalar-first, batched, the reported residuals)
is :func:`rwsdk.conventions.quat_wxyz_to_matrix`, :func:`rwsdk.conventions.pose_errors`.
"""

from __future__ import annotations

import numpy as np

from rwsdk.errors import MissingDependencyError

try:
    from numba import njit
except ImportError as exc:  # pragma: no cover - numba is part of the robotics extra
    raise MissingDependencyError(module="numba", extra="robotics") from exc


@njit(cache=True)
def exp3(w):
    """Rotation (3, 3) of the rotation vector ``w`` (3,) [rad] (Rodrigues)."""
    th = np.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    R = np.eye(3)
    if th < 1e-12:
        return R
    x, y, z = w[0] / th, w[1] / th, w[2] / th
    c, s = np.cos(th), np.sin(th)
    C = 1.0 - c
    R[0, 0], R[0, 1], R[0, 2] = c + x * x * C, x * y * C - z * s, x * z * C + y * s
    R[1, 0], R[1, 1], R[1, 2] = y * x * C + z * s, c + y * y * C, y * z * C - x * s
    R[2, 0], R[2, 1], R[2, 2] = z * x * C - y * s, z * y * C + x * s, c + z * z * C
    return R


@njit(cache=True)
def log3(R):
    """Rotation vector (3,) [rad] of the rotation ``R`` (3, 3), angle in [0, pi]."""
    c = min(1.0, max(-1.0, 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)))
    th = np.arccos(c)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) * 0.5
    if th < 1e-6:
        return v
    if th < np.pi - 1e-4:
        return v * (th / np.sin(th))
    k = 0  # near pi: the axis from the symmetric part, its sign from the skew part
    for i in range(1, 3):
        if R[i, i] > R[k, k]:
            k = i
    a = np.array([0.5 * (R[0, k] + R[k, 0]), 0.5 * (R[1, k] + R[k, 1]), 0.5 * (R[2, k] + R[k, 2])])
    a[k] = R[k, k] - c
    a /= np.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    if a[0] * v[0] + a[1] * v[1] + a[2] * v[2] < 0.0:
        a = -a
    return a * th


@njit(cache=True)
def jr_inv(e):
    """(3, 3) inverse right Jacobian of SO(3) at rotation vector ``e``: d log(R0 exp(d)) / dd."""
    th2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2]
    th = np.sqrt(th2)
    if th < 1e-4:
        a = 1.0 / 12.0
    else:
        a = 1.0 / th2 - (1.0 + np.cos(th)) / (2.0 * th * np.sin(th))
    S = np.array([[0.0, -e[2], e[1]], [e[2], 0.0, -e[0]], [-e[1], e[0], 0.0]])
    return np.eye(3) + 0.5 * S + a * (S @ S)


@njit(cache=True)
def quat_xyzw_to_matrix(x, y, z, w):
    """(3, 3) rotation of the quaternion (x, y, z, w), scalar last (normalised here)."""
    n = np.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


@njit(cache=True)
def matrix_to_quat_xyzw(R):
    """Unit quaternion (x, y, z, w) (4,), scalar last, of the rotation ``R`` (3, 3), w >= 0 (Shepperd's method)."""
    q = np.empty(4)
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0.0:
        s = 2.0 * np.sqrt(1.0 + tr)
        q[3], q[0], q[1], q[2] = 0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q[3], q[0], q[1], q[2] = (R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q[3], q[0], q[1], q[2] = (R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q[3], q[0], q[1], q[2] = (R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s
    if q[3] < 0.0:
        q = -q
    return q / np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])


@njit(cache=True)
def pose_error(R, p, target, e_out):
    """e_out (6,) = [p_target - p; log(R_target R^T)] (world-frame rotation vector); returns the angle [rad].

    The compiled twin of :func:`rwsdk.conventions.pose_errors` for one pose (R (3, 3), p (3,) [m]) against
    ``target`` (4, 4), plus the error vector the LM loops step on. Its angle comes from arccos of the clamped trace
    (what the solvers' stopping tests were tuned on); the residuals the SDK reports use the numpy function.
    """
    for i in range(3):
        e_out[i] = target[i, 3] - p[i]
    # E = R_target @ R^T, entry by entry (no allocation)
    e00 = target[0, 0] * R[0, 0] + target[0, 1] * R[0, 1] + target[0, 2] * R[0, 2]
    e01 = target[0, 0] * R[1, 0] + target[0, 1] * R[1, 1] + target[0, 2] * R[1, 2]
    e02 = target[0, 0] * R[2, 0] + target[0, 1] * R[2, 1] + target[0, 2] * R[2, 2]
    e10 = target[1, 0] * R[0, 0] + target[1, 1] * R[0, 1] + target[1, 2] * R[0, 2]
    e11 = target[1, 0] * R[1, 0] + target[1, 1] * R[1, 1] + target[1, 2] * R[1, 2]
    e12 = target[1, 0] * R[2, 0] + target[1, 1] * R[2, 1] + target[1, 2] * R[2, 2]
    e20 = target[2, 0] * R[0, 0] + target[2, 1] * R[0, 1] + target[2, 2] * R[0, 2]
    e21 = target[2, 0] * R[1, 0] + target[2, 1] * R[1, 1] + target[2, 2] * R[1, 2]
    e22 = target[2, 0] * R[2, 0] + target[2, 1] * R[2, 1] + target[2, 2] * R[2, 2]
    tr = e00 + e11 + e22
    c = min(1.0, max(-1.0, 0.5 * (tr - 1.0)))
    angle = np.arccos(c)
    vx = 0.5 * (e21 - e12)
    vy = 0.5 * (e02 - e20)
    vz = 0.5 * (e10 - e01)
    if angle < 1e-6:
        e_out[3], e_out[4], e_out[5] = vx, vy, vz
    elif angle < np.pi - 1e-4:
        f = angle / np.sin(angle)
        e_out[3], e_out[4], e_out[5] = f * vx, f * vy, f * vz
    else:
        # near pi: axis from the largest diagonal entry of (E + I) / 2
        s01, s02, s12 = 0.5 * (e01 + e10), 0.5 * (e02 + e20), 0.5 * (e12 + e21)
        if e00 >= e11 and e00 >= e22:
            x = np.sqrt(max(1e-300, 0.5 * (e00 + 1.0)))
            ax, ay, az = x, s01 / (2 * x), s02 / (2 * x)
        elif e11 >= e22:
            y = np.sqrt(max(1e-300, 0.5 * (e11 + 1.0)))
            ax, ay, az = s01 / (2 * y), y, s12 / (2 * y)
        else:
            z = np.sqrt(max(1e-300, 0.5 * (e22 + 1.0)))
            ax, ay, az = s02 / (2 * z), s12 / (2 * z), z
        if ax * vx + ay * vy + az * vz < 0:
            ax, ay, az = -ax, -ay, -az
        n = np.sqrt(ax * ax + ay * ay + az * az)
        e_out[3], e_out[4], e_out[5] = angle * ax / n, angle * ay / n, angle * az / n
    return angle
