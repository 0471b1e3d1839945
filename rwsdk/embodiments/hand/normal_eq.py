"""Jitted Gauss-Newton normal equations of the hand cost (see :mod:`rwsdk.embodiments.hand.kernels`); the solve is
:func:`rwsdk.ik.box_qp.chol_solve`."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _accumulate(H, g, Jr, e0, e1, e2, w):
    """H += w Jr^T Jr, g += w Jr^T e for one 3-row residual with Jacobian Jr (3, n)."""
    n = H.shape[0]
    for i in range(n):
        a0, a1, a2 = Jr[0, i], Jr[1, i], Jr[2, i]
        g[i] += w * (a0 * e0 + a1 * e1 + a2 * e2)
        for j in range(i, n):
            H[i, j] += w * (a0 * Jr[0, j] + a1 * Jr[1, j] + a2 * Jr[2, j])


@njit(cache=True)
def _normal_equations(pts, jac, q, q_prev, q_rest, pa, pb, tgt, w, ca, cb, cd, w_t, w_r, w_c, hi, hc, hn, hw):
    n = q.shape[0]
    H = np.zeros((n, n))
    g = np.zeros(n)
    Jr = np.empty((3, n))
    for k in range(pa.shape[0]):
        if w[k] == 0.0:
            continue
        a, b = pa[k], pb[k]
        e0, e1, e2 = pts[a, 0] - tgt[k, 0], pts[a, 1] - tgt[k, 1], pts[a, 2] - tgt[k, 2]
        if b >= 0:
            e0, e1, e2 = e0 - pts[b, 0], e1 - pts[b, 1], e2 - pts[b, 2]
            for r in range(3):
                for c in range(n):
                    Jr[r, c] = jac[a, r, c] - jac[b, r, c]
            _accumulate(H, g, Jr, e0, e1, e2, w[k])
        else:
            _accumulate(H, g, jac[a], e0, e1, e2, w[k])
    for k in range(ca.shape[0]):
        a, b = ca[k], cb[k]
        v0, v1, v2 = pts[a, 0] - pts[b, 0], pts[a, 1] - pts[b, 1], pts[a, 2] - pts[b, 2]
        dist = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        gap = cd[k] - dist
        if gap > 0 and dist > 1e-9:
            for c in range(n):  # d gap / dq = -u^T (J_a - J_b)
                Jr[0, c] = (
                    -(
                        v0 * (jac[a, 0, c] - jac[b, 0, c])
                        + v1 * (jac[a, 1, c] - jac[b, 1, c])
                        + v2 * (jac[a, 2, c] - jac[b, 2, c])
                    )
                    / dist
                )
            for i in range(n):
                g[i] += w_c * gap * Jr[0, i]
                for j in range(i, n):
                    H[i, j] += w_c * Jr[0, i] * Jr[0, j]
    for k in range(hi.shape[0]):
        a = hi[k]
        gap = -(hn[k, 0] * (pts[a, 0] - hc[k, 0]) + hn[k, 1] * (pts[a, 1] - hc[k, 1]) + hn[k, 2] * (pts[a, 2] - hc[k, 2]))
        if gap > 0 and hw[k] > 0:
            for c in range(n):  # d gap / dq = -n^T J_a
                Jr[0, c] = -(hn[k, 0] * jac[a, 0, c] + hn[k, 1] * jac[a, 1, c] + hn[k, 2] * jac[a, 2, c])
            for i in range(n):
                g[i] += hw[k] * gap * Jr[0, i]
                for j in range(i, n):
                    H[i, j] += hw[k] * Jr[0, i] * Jr[0, j]
    for i in range(n):
        H[i, i] += w_t + w_r
        g[i] += w_t * (q[i] - q_prev[i]) + w_r * (q[i] - q_rest[i])
        for j in range(i):
            H[i, j] = H[j, i]
    return H, g
