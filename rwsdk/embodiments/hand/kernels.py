"""Numba-jitted forward kinematics, point Jacobians and the per-frame damped Gauss-Newton solve.

Pure array code over :class:`rwsdk.embodiments.hand.model.HandKinematics` (tree of revolute joints in the palm
frame). ``tests/test_hands_kinematics.py`` checks FK and Jacobians against Pinocchio.

Cost of one frame (independent joints q, n of them; residual terms k, penetration pairs c)::

    sum_k w_k |p_a(q) - p_b(q) - t_k|^2 + w_t |q - q_prev|^2 + w_r |q - q_rest|^2
      + w_c sum_c max(0, d_c - |p_a(q) - p_b(q)|)^2 + sum_h w_h max(0, -n_h . (p_h(q) - c_h))^2,
    lower <= q <= upper (hard)

solved by Levenberg-Marquardt (:mod:`rwsdk.embodiments.hand.lm`) whose steps are exact on the joint box
(the solver core's :func:`rwsdk.ik.lm_core.box_step`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rwsdk.kinematics.tree_kernels import joint_frames


@njit(cache=True)
def _point(R, p, jn, local, out, i):
    for r in range(3):
        out[i, r] = R[jn, r, 0] * local[0] + R[jn, r, 1] * local[1] + R[jn, r, 2] * local[2] + p[jn, r]


@njit(cache=True)
def _full(q, A, b):
    J, n = A.shape
    qf = np.empty(J)
    for r in range(J):
        acc = b[r]
        for c in range(n):
            acc += A[r, c] * q[c]
        qf[r] = acc
    return qf


@njit(cache=True)
def points_and_jacobians(q, A, b, parents, placements, axes, ancestors, point_joint, point_local):
    """Points (P, 3) [m] in the palm frame and their Jacobians (P, 3, n) w.r.t. the independent joints ``q`` (n,)."""
    R, p = joint_frames(_full(q, A, b), parents, placements, axes)
    P = point_joint.shape[0]
    J, n = A.shape
    pts = np.empty((P, 3))
    jac = np.zeros((P, 3, n))
    for i in range(P):
        jn = point_joint[i]
        if jn < 0:
            pts[i, 0], pts[i, 1], pts[i, 2] = point_local[i, 0], point_local[i, 1], point_local[i, 2]
            continue
        _point(R, p, jn, point_local[i], pts, i)
        for a in range(J):
            if ancestors[jn, a]:
                ax0, ax1, ax2 = axes[a, 0], axes[a, 1], axes[a, 2]
                z0 = R[a, 0, 0] * ax0 + R[a, 0, 1] * ax1 + R[a, 0, 2] * ax2
                z1 = R[a, 1, 0] * ax0 + R[a, 1, 1] * ax1 + R[a, 1, 2] * ax2
                z2 = R[a, 2, 0] * ax0 + R[a, 2, 1] * ax1 + R[a, 2, 2] * ax2
                d0, d1, d2 = pts[i, 0] - p[a, 0], pts[i, 1] - p[a, 1], pts[i, 2] - p[a, 2]
                c0, c1, c2 = z1 * d2 - z2 * d1, z2 * d0 - z0 * d2, z0 * d1 - z1 * d0
                for c in range(n):  # chain through the mimic reduction: d q_full[a] / d q[c] = A[a, c]
                    w = A[a, c]
                    if w != 0.0:
                        jac[i, 0, c] += c0 * w
                        jac[i, 1, c] += c1 * w
                        jac[i, 2, c] += c2 * w
    return pts, jac


@njit(cache=True)
def points_only(q, A, b, parents, placements, axes, point_joint, point_local):
    """Points (P, 3) [m] in the palm frame at independent joints ``q`` (n,)."""
    R, p = joint_frames(_full(q, A, b), parents, placements, axes)
    pts = np.empty((point_joint.shape[0], 3))
    for i in range(point_joint.shape[0]):
        jn = point_joint[i]
        if jn < 0:
            pts[i, 0], pts[i, 1], pts[i, 2] = point_local[i, 0], point_local[i, 1], point_local[i, 2]
        else:
            _point(R, p, jn, point_local[i], pts, i)
    return pts


@njit(cache=True)
def _cost(pts, q, q_prev, q_rest, pa, pb, tgt, w, ca, cb, cd, w_t, w_r, w_c, hi, hc, hn, hw):
    c = 0.0
    for k in range(pa.shape[0]):
        a, b = pa[k], pb[k]
        e0, e1, e2 = pts[a, 0] - tgt[k, 0], pts[a, 1] - tgt[k, 1], pts[a, 2] - tgt[k, 2]
        if b >= 0:
            e0, e1, e2 = e0 - pts[b, 0], e1 - pts[b, 1], e2 - pts[b, 2]
        c += w[k] * (e0 * e0 + e1 * e1 + e2 * e2)
    for i in range(q.shape[0]):
        dq, dr = q[i] - q_prev[i], q[i] - q_rest[i]
        c += w_t * dq * dq + w_r * dr * dr
    for k in range(ca.shape[0]):
        a, b = ca[k], cb[k]
        v0, v1, v2 = pts[a, 0] - pts[b, 0], pts[a, 1] - pts[b, 1], pts[a, 2] - pts[b, 2]
        gap = cd[k] - np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        if gap > 0:
            c += w_c * gap * gap
    for k in range(hi.shape[0]):  # half-spaces n . (p - c) >= 0 (object surfaces, sphere radius folded into c)
        a = hi[k]
        gap = -(hn[k, 0] * (pts[a, 0] - hc[k, 0]) + hn[k, 1] * (pts[a, 1] - hc[k, 1]) + hn[k, 2] * (pts[a, 2] - hc[k, 2]))
        if gap > 0:
            c += hw[k] * gap * gap
    return c
