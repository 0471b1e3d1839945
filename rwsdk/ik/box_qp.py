"""numba kernels: the small dense solves of the solver core's step (no allocation; n up to a humanoid's ~40).

``box_qp`` solves  min 0.5 dq^T H dq - g^T dq  s.t.  lo <= q + dq <= hi  exactly: a primal-dual active set
(all violated bounds fixed at once, wrong-signed multipliers released at once; a few Cholesky solves however
many bounds are active), and where that does not settle, the primal active-set method from dq = 0 (one
bound per Cholesky solve, finite); ``chol_solve`` is the Cholesky solve both use on the free joints. Work arrays come from
:func:`rwsdk.ik.lm_core.step_workspace` (``sw``); the three solvers reach ``box_qp`` through
:func:`rwsdk.ik.lm_core.box_step`, the damped step they share.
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
def box_qp(H, g, q, lo, hi, dq, sw):
    """dq = argmin 0.5 dq^T H dq - g^T dq  s.t.  lo <= q + dq <= hi, exactly (module docstring).

    H positive definite, q inside the box; a bound may be -inf / +inf. Returns False (dq unusable) when H
    restricted to the free joints is not positive definite. ``sw``: :func:`rwsdk.ik.lm_core.step_workspace`
    (its entries 1-8 are used here).
    """
    n = q.shape[0]
    settled = _primal_dual(H, g, q, lo, hi, dq, sw, 8)
    if settled < 0:
        return False
    if settled > 0:
        return True
    fixed, side = sw[7], sw[8]
    for i in range(n):  # the last primal-dual iterate projected into the box: a feasible start, its bounds fixed
        x = min(max(q[i] + dq[i], lo[i]), hi[i])
        fixed[i] = side[i] != 0 or x == lo[i] or x == hi[i]
        dq[i] = x - q[i]
    return primal_active_set(H, g, q, lo, hi, dq, sw, True)


@njit(cache=True)
def _primal_dual(H, g, q, lo, hi, dq, sw, max_passes):
    """Primal-dual active set (Hintermueller, Ito, Kunisch 2002) from the unconstrained step: 1 when the sets
    settle within ``max_passes`` (dq is then the KKT point: feasible, every active bound's multiplier of the
    right sign), 0 when they do not, -1 when a free block is not positive definite."""
    L, x, rf, idx, side = sw[1], sw[2], sw[3], sw[6], sw[8]
    n = q.shape[0]
    tol = 0.0  # multipliers within rounding of 0 keep their bound (else such a bound flips on every pass)
    for i in range(n):
        side[i] = 2 if hi[i] - lo[i] <= 0.0 else 0  # 2: no room (dq = lo - q); -1 / 1: at lo / hi; 0: free
        tol = max(tol, abs(g[i]))
    tol *= 1e-12
    for _ in range(max_passes):
        k = 0
        for i in range(n):
            if side[i] == 0:
                idx[k] = i
                k += 1
            else:
                dq[i] = (hi[i] if side[i] == 1 else lo[i]) - q[i]
        for a in range(k):
            i = idx[a]
            s = g[i]
            for j in range(n):
                if side[j] != 0:
                    s -= H[i, j] * dq[j]
            rf[a] = s
        if k > 0:
            if not chol_solve(H, rf, idx, k, L, x):
                return -1
            for a in range(k):
                dq[idx[a]] = x[a]
        changed = False
        for i in range(n):
            if side[i] == 0:
                if q[i] + dq[i] < lo[i]:
                    side[i], changed = -1, True
                elif q[i] + dq[i] > hi[i]:
                    side[i], changed = 1, True
            elif side[i] != 2:
                grad = -g[i]  # d objective / d dq_i: >= 0 at a lower bound, <= 0 at an upper one
                for j in range(n):
                    grad += H[i, j] * dq[j]
                if (side[i] == -1 and grad < -tol) or (side[i] == 1 and grad > tol):
                    side[i], changed = 0, True
        if not changed:
            return 1
    return 0


@njit(cache=True)
def primal_active_set(H, g, q, lo, hi, dq, sw, warm=False):
    """``box_qp`` by the primal active-set method from dq = 0 (``warm``: from the feasible dq given, the
    coordinates flagged in ``sw[7]`` fixed at their bound): steps to the first blocking bound and fixes it;
    releases a fixed joint whose multiplier has the wrong sign; exact after finitely many steps."""
    L, x, rf, p, grad, idx, fixed = sw[1], sw[2], sw[3], sw[4], sw[5], sw[6], sw[7]
    n = q.shape[0]
    if not warm:
        for i in range(n):
            dq[i] = 0.0
            fixed[i] = hi[i] - lo[i] <= 0.0
    tol = 0.0
    for i in range(n):
        tol = max(tol, abs(g[i]))
    tol *= 1e-12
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
            if not chol_solve(H, rf, idx, k, L, x):
                return False
            for a in range(k):
                p[idx[a]] = x[a]
                pnorm = max(pnorm, abs(x[a]))
        if pnorm < 1e-14:
            worst, which = tol, -1  # a multiplier within rounding of 0 is not released (it would cycle)
            for i in range(n):
                if fixed[i] and hi[i] - lo[i] > 0.0:
                    at_lo = q[i] + dq[i] - lo[i] <= hi[i] - q[i] - dq[i]  # the nearer bound
                    viol = -grad[i] if at_lo else grad[i]
                    if viol > worst:
                        worst, which = viol, i
            if which < 0:
                return True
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
    return True
