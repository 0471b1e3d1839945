"""Jitted Levenberg-Marquardt over a whole sequence, warm-started frame to frame.

The cost: see :mod:`rwsdk.embodiments.hand.kernels`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rwsdk.embodiments.hand.kernels import _cost, points_and_jacobians, points_only
from rwsdk.embodiments.hand.normal_eq import _normal_equations
from rwsdk.ik.box_qp import chol_solve


@njit(cache=True)
def solve_frame(
    q0,
    q_prev,
    q_rest,
    lower,
    upper,
    A,
    b,
    parents,
    placements,
    axes,
    ancestors,
    point_joint,
    point_local,
    pa,
    pb,
    tgt,
    w,
    ca,
    cb,
    cd,
    w_t,
    w_r,
    w_c,
    max_iter,
    tol,
    hi,
    hc,
    hn,
    hw,
):
    """One frame from ``q0``: returns (q (n,), cost, iterations, converged)."""
    n = q0.shape[0]
    q = np.minimum(np.maximum(q0, lower), upper)
    lam = 1e-6
    pts, jac = points_and_jacobians(q, A, b, parents, placements, axes, ancestors, point_joint, point_local)
    cost = _cost(pts, q, q_prev, q_rest, pa, pb, tgt, w, ca, cb, cd, w_t, w_r, w_c, hi, hc, hn, hw)
    it = 0
    converged = False
    while it < max_iter:
        it += 1
        H, g = _normal_equations(pts, jac, q, q_prev, q_rest, pa, pb, tgt, w, ca, cb, cd, w_t, w_r, w_c, hi, hc, hn, hw)
        for i in range(n):  # freeze joints pressed against a bound
            if (q[i] <= lower[i] + 1e-12 and g[i] > 0) or (q[i] >= upper[i] - 1e-12 and g[i] < 0):
                H[i, :] = 0.0
                H[:, i] = 0.0
                H[i, i] = 1.0
                g[i] = 0.0
        accepted = False
        step = np.empty(n)
        idx, L = np.arange(n), np.empty((n, n))
        for _ in range(12):
            Hd = H.copy()
            for i in range(n):
                Hd[i, i] += lam * (1.0 + H[i, i])
            if not chol_solve(Hd, g, idx, n, L, step):
                lam *= 10.0
                continue
            q_new = np.minimum(np.maximum(q - step, lower), upper)
            pts_new = points_only(q_new, A, b, parents, placements, axes, point_joint, point_local)
            c_new = _cost(pts_new, q_new, q_prev, q_rest, pa, pb, tgt, w, ca, cb, cd, w_t, w_r, w_c, hi, hc, hn, hw)
            if c_new <= cost:
                accepted = True
                break
            lam *= 10.0
        if not accepted:
            converged = True  # no descent direction left: a (constrained) local minimum
            break
        moved = np.max(np.abs(q_new - q))
        rel = (cost - c_new) / max(cost, 1e-300)
        q = q_new
        cost = c_new
        lam = max(lam * 0.3, 1e-9)
        if moved < tol or rel < 1e-10:
            converged = True
            break
        pts, jac = points_and_jacobians(q, A, b, parents, placements, axes, ancestors, point_joint, point_local)
    return q, cost, it, converged


@njit(cache=True)
def solve_sequence(
    q_init,
    q_rest,
    lower,
    upper,
    A,
    b,
    parents,
    placements,
    axes,
    ancestors,
    point_joint,
    point_local,
    pa,
    pb,
    targets,
    weights,
    valid,
    ca,
    cb,
    cd,
    w_t,
    w_r,
    w_c,
    max_iter,
    tol,
    restart_cost,
    h_idx,
    h_c,
    h_n,
    h_w,
):
    """All T frames: targets (T, K, 3) [m], weights (T, K), valid (T,). Invalid frames hold the previous q.

    Half-space terms: point indices h_idx (H,), plane points h_c and normals h_n (T, H, 3), weights h_w (T, H).

    A frame whose warm-started cost stays above ``restart_cost`` is solved again from ``q_rest`` and
    from the middle of the joint box; the lowest cost wins (escapes local minima, e.g. a crossed thumb).

    Returns q (T, n), cost (T,), iterations (T,), converged (T,).
    """
    T = targets.shape[0]
    n = q_init.shape[0]
    Q = np.empty((T, n))
    cost = np.full(T, np.nan)
    iters = np.zeros(T, dtype=np.int64)
    conv = np.zeros(T, dtype=np.bool_)
    q = q_init.copy()
    first = True
    for t in range(T):
        if not valid[t]:
            Q[t] = q
            continue
        wt = 0.0 if first else w_t  # no velocity penalty towards the initial guess
        q_prev = q.copy()
        c, it, ok = 0.0, 0, False
        for attempt in range(3):  # the warm start; if its cost exceeds restart_cost, the rest pose and mid-range too
            if attempt == 0:
                q0 = q_prev
            elif attempt == 1:
                q0 = q_rest.copy()
            else:
                q0 = 0.5 * (lower + upper)
            q2, c2, it2, ok2 = solve_frame(
                q0, q_prev, q_rest, lower, upper, A, b, parents, placements, axes, ancestors, point_joint,
                point_local, pa, pb, targets[t], weights[t], ca, cb, cd, wt, w_r, w_c, max_iter, tol, h_idx,
                h_c[t], h_n[t], h_w[t],
            )  # fmt: skip
            it += it2
            if attempt == 0 or c2 < c:
                q, c, ok = q2, c2, ok2
            if attempt == 0 and c <= restart_cost:
                break
        first = False
        Q[t] = q
        cost[t] = c
        iters[t] = it
        conv[t] = ok
    return Q, cost, iters, conv
