"""Jitted Levenberg-Marquardt over a whole sequence, warm-started frame to frame.

The cost: see :mod:`rwsdk.embodiments.hand.kernels`. The step is the solver core's
:func:`rwsdk.ik.lm_core.box_step` (exact on the joint box, Marquardt's scaling ``lam (1 + H_ii)``); the hand's
own parts are its terms, its damping schedule (up to 12 tries per iteration at x10, then x0.3) and its
stopping rule (a step below ``tol`` or a relative cost decrease below 1e-10).

When ``q`` is longer than the hand's independent joints, the extra 6 coordinates are the movable palm of
:mod:`rwsdk.embodiments.hand.palm_base` (contact-aware retargeting); otherwise the path is the plain hand's.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rwsdk.embodiments.hand.kernels import _cost, points_and_jacobians, points_only
from rwsdk.embodiments.hand.normal_eq import _normal_equations
from rwsdk.embodiments.hand.palm_base import add_base_normal, apply_base, apply_base_jacobian, base_cost
from rwsdk.ik.lm_core import box_step, step_workspace


@njit(cache=True)
def _points_jac(q, center, A, b, parents, placements, axes, ancestors, point_joint, point_local):
    n = A.shape[1]
    if q.shape[0] == n:
        return points_and_jacobians(q, A, b, parents, placements, axes, ancestors, point_joint, point_local)
    pts, jac = points_and_jacobians(q[:n], A, b, parents, placements, axes, ancestors, point_joint, point_local)
    return apply_base_jacobian(pts, jac, q[n:], center)


@njit(cache=True)
def points_with_base(q, center, A, b, parents, placements, axes, point_joint, point_local):
    """Points (P, 3) [m] palm frame at ``q``: the independent joints, then (optionally) the 6 base coordinates."""
    n = A.shape[1]
    if q.shape[0] == n:
        return points_only(q, A, b, parents, placements, axes, point_joint, point_local)
    return apply_base(points_only(q[:n], A, b, parents, placements, axes, point_joint, point_local), q[n:], center)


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
    sw,
    center,
    wb,
    wbt,
):
    """One frame from ``q0``: returns (q (n,), cost, iterations, converged). ``sw``: :func:`step_workspace` (n).

    Base coordinates (q longer than A's columns): ``center`` (3,) [m], posture ``wb`` and temporal ``wbt`` weights (6,).
    """
    n = q0.shape[0]
    nf = A.shape[1]
    q = np.minimum(np.maximum(q0, lower), upper)
    step = np.empty(n)
    lam = 1e-6
    pts, jac = _points_jac(q, center, A, b, parents, placements, axes, ancestors, point_joint, point_local)
    cost = _cost(pts, q, q_prev, q_rest, pa, pb, tgt, w, ca, cb, cd, w_t, w_r, w_c, hi, hc, hn, hw)
    cost += base_cost(q, q_prev, nf, wb, wbt)
    it = 0
    converged = False
    while it < max_iter:
        it += 1
        H, g = _normal_equations(pts, jac, q, q_prev, q_rest, pa, pb, tgt, w, ca, cb, cd, w_t, w_r, w_c, hi, hc, hn, hw)
        add_base_normal(H, g, q, q_prev, nf, wb, wbt)
        g = -g  # _normal_equations gives the cost gradient; box_step takes the descent side
        accepted = False
        for _ in range(12):
            if not box_step(H, g, lam, True, q, lower, upper, step, sw, False):  # H is reused by the retries
                lam *= 10.0
                continue
            q_new = np.minimum(np.maximum(q + step, lower), upper)  # inside already; the clip absorbs rounding
            pts_new = points_with_base(q_new, center, A, b, parents, placements, axes, point_joint, point_local)
            c_new = _cost(pts_new, q_new, q_prev, q_rest, pa, pb, tgt, w, ca, cb, cd, w_t, w_r, w_c, hi, hc, hn, hw)
            c_new += base_cost(q_new, q_prev, nf, wb, wbt)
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
        pts, jac = _points_jac(q, center, A, b, parents, placements, axes, ancestors, point_joint, point_local)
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
    center,
    wb,
    wbt,
):
    """All T frames: targets (T, K, 3) [m], weights (T, K), valid (T,). Invalid frames hold the previous q.

    Half-space terms: point indices h_idx (H,), plane points h_c and normals h_n (T, H, 3), weights h_w (T, H).
    ``q_init`` longer than A's columns: the movable palm (see :func:`solve_frame`; ``center``, per-frame posture
    weights ``wb`` (T, 6), temporal weights ``wbt`` (6,)).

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
    sw = step_workspace(n)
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
                h_c[t], h_n[t], h_w[t], sw, center, wb[t], wbt,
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
