"""numba kernels: the small dense solves of the built-in IK step (no allocation, n <= ~10 joints).

``box_qp`` solves  min 0.5 dq^T H dq - g^T dq  s.t.  lo <= q + dq <= hi  exactly with a primal active-set
method; ``chol_solve`` is the Cholesky solve it uses on the free joints. Work arrays come from
:func:`rwsdk.ik.builtin_kernels.workspace` (``ws``).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def chol_solve(A, b, idx, k, L, x):
    """x[:k] = A[idx, idx]^-1 b[:k] by Cholesky; False (x unset) when A[idx, idx] is not positive definite.

    ``L`` (>= k, >= k) and ``x`` (>= k,) are work / output arrays; the hand and humanoid solvers call it with
    ``idx = arange(n)`` on their whole normal equations.
    """
    for i in range(k):
        for j in range(i + 1):
            s = A[idx[i], idx[j]]
            for t in range(j):
                s -= L[i, t] * L[j, t]
            if i == j:
                if s <= 0.0:
                    return False
                L[i, i] = np.sqrt(s)
            else:
                L[i, j] = s / L[j, j]
    for i in range(k):
        s = b[i]
        for t in range(i):
            s -= L[i, t] * x[t]
        x[i] = s / L[i, i]
    for i in range(k - 1, -1, -1):
        s = x[i]
        for t in range(i + 1, k):
            s -= L[t, i] * x[t]
        x[i] = s / L[i, i]
    return True


@njit(cache=True)
def box_qp(H, g, q, lo, hi, dq, ws):
    """dq = argmin 0.5 dq^T H dq - g^T dq  s.t.  lo <= q + dq <= hi (primal active set from dq = 0).

    Steps to the first blocking bound and fixes it; releases a fixed joint whose multiplier has the
    wrong sign; exact after finitely many steps (H positive definite, q inside the box).
    """
    f, idx, fixed = ws
    L, x, rf, p, grad = f[13], f[14], f[15], f[16], f[17]
    n = q.shape[0]
    for i in range(n):
        dq[i] = 0.0
        fixed[i] = hi[i] - lo[i] <= 0.0
    for _ in range(4 * n + 4):
        k = 0
        for i in range(n):
            s = -g[i]
            for j in range(n):
                s += H[i, j] * dq[j]
            grad[i] = s
            p[i] = 0.0
            if not fixed[i]:
                idx[k] = i
                k += 1
        pnorm = 0.0
        if k > 0:
            for a in range(k):
                rf[a] = -grad[idx[a]]
            chol_solve(H, rf, idx, k, L, x)
            for a in range(k):
                p[idx[a]] = x[a]
                pnorm = max(pnorm, abs(x[a]))
        if pnorm < 1e-14:
            worst, which = 0.0, -1
            for i in range(n):
                if fixed[i] and hi[i] - lo[i] > 0.0:
                    at_lo = q[i] + dq[i] <= lo[i] + 1e-15
                    viol = -grad[i] if at_lo else grad[i]
                    if viol > worst:
                        worst, which = viol, i
            if which < 0:
                return
            fixed[which] = False
            continue
        alpha, block = 1.0, -1
        for a in range(k):
            i = idx[a]
            if p[i] > 0.0:
                room = (hi[i] - q[i] - dq[i]) / p[i]
            elif p[i] < 0.0:
                room = (lo[i] - q[i] - dq[i]) / p[i]
            else:
                continue
            if room < alpha:
                alpha, block = max(room, 0.0), i
        for i in range(n):
            dq[i] += alpha * p[i]
        if block >= 0:
            fixed[block] = True
            dq[block] = (hi[block] if p[block] > 0.0 else lo[block]) - q[block]
