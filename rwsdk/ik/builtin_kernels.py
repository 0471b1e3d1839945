"""numba kernels of the built-in solver: box-bounded Levenberg-Marquardt on the TCP pose, per frame and
per sequence, with a null-space posture step that never biases the pose.

Per iteration: e = [p* - p; log(R* R^T)] weighted by w = (pos_w^2 x3, rot_w^2 x3); H = J^T W J + lam I,
g = J^T W e, lam = mu * (e^T W e) + 1e-12 (Sugihara's damping); the step is the shared
:func:`rwsdk.ik.lm_core.box_step` (its in-place form written out here): H dq = g solved on the box
[lo - q, hi - q] exactly (rwsdk.ik.box_qp), so q stays inside [lo, hi] by construction. A step is accepted
when the weighted cost drops (mu shrinks), else mu grows and the step is retried (a damped H that is not
positive definite counts as rejected). After convergence, the posture step k * lam_n (J^T W J + lam_n I)^-1 z
(z = pull target - q) moves only along (near) null-space directions; it is kept only when the pose still
meets the tolerances after re-converging. All work arrays are allocated once per sequence.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rwsdk.ik.box_qp import box_qp, chol_solve
from rwsdk.ik.lm_core import step_workspace
from rwsdk.kinematics.chain_kernels import fk_jac
from rwsdk.kinematics.rotation_kernels import pose_error


@njit(cache=True)
def workspace(n, m):
    """Work arrays for n joints and an m-joint chain: (f, step work of :func:`rwsdk.ik.lm_core.box_step`)."""
    f = (np.empty((2 * m + 7, 3)), np.empty((3, 3)), np.empty(3), np.empty((6, n)), np.empty(6),
         np.empty((3, 3)), np.empty(3), np.empty((6, n)), np.empty(6),
         np.empty(n), np.empty(n), np.empty((n, n)), np.empty(n), np.empty((n, n)), np.empty(n),
         np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n))  # fmt: skip
    return f, step_workspace(n)


@njit(cache=True)
def _eval(q, target, P, A, types, qidx, tip, w, R, p, J, e, scratch):
    fk_jac(q, P, A, types, qidx, tip, R, p, J, True, scratch)
    ang = pose_error(R, p, target, e)
    cost = 0.0
    for i in range(6):
        cost += w[i] * e[i] * e[i]
    return cost, np.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]), ang


@njit(cache=True)
def _lm(q, target, lo, hi, w, P, A, types, qidx, tip, max_iters, stop_pos, stop_rot, ws):
    """Run LM from q (modified in place). Returns (pos_err, rot_err, iterations); ws[0][3] holds J at q."""
    f = ws[0]
    scratch, R, p, J, e, Rc, pc, Jc, ec, dq, qc, H, g = (
        f[0],
        f[1],
        f[2],
        f[3],
        f[4],
        f[5],
        f[6],
        f[7],
        f[8],
        f[9],
        f[10],
        f[11],
        f[12],
    )
    n = q.shape[0]
    for i in range(n):
        q[i] = min(max(q[i], lo[i]), hi[i])
    cost, pos, ang = _eval(q, target, P, A, types, qidx, tip, w, R, p, J, e, scratch)
    mu = 1.0
    it = 0
    while it < max_iters and not (pos < stop_pos and ang < stop_rot):
        it += 1
        lam = mu * cost + 1e-12
        for i in range(n):
            s = 0.0
            for r in range(6):
                s += J[r, i] * w[r] * e[r]
            g[i] = s
            for j in range(i, n):
                s = 0.0
                for r in range(6):
                    s += J[r, i] * w[r] * J[r, j]
                H[i, j] = s
                H[j, i] = s
        for i in range(n):  # box_step(H, g, lam, False, q, lo, hi, dq, ws[1], True) written out: the fast path
            H[i, i] += lam  # (through box_step a 6-DoF arm's whole solve took 8-15 % longer, docs/ik.md)
        ok = box_qp(H, g, q, lo, hi, dq, ws[1])
        c2, pos2, ang2 = np.inf, pos, ang
        if ok:
            for i in range(n):
                qc[i] = min(max(q[i] + dq[i], lo[i]), hi[i])
            c2, pos2, ang2 = _eval(qc, target, P, A, types, qidx, tip, w, Rc, pc, Jc, ec, scratch)
        if c2 < cost:
            for i in range(n):
                q[i] = qc[i]
                for r in range(6):
                    J[r, i] = Jc[r, i]
            for r in range(6):
                e[r] = ec[r]
            cost, pos, ang = c2, pos2, ang2
            mu = max(mu * 0.3, 1e-6)
        else:
            mu *= 5.0
            if mu > 1e8:
                break
    return pos, ang, it


@njit(cache=True)
def solve_frame(q, target, lo, hi, w, P, A, types, qidx, tip, max_iters, pos_tol, rot_tol, pull, gain, ws):
    """Solve one frame from q (modified in place). Returns (pos_err, rot_err, iterations)."""
    n = q.shape[0]
    f = ws[0]
    pos, ang, it = _lm(q, target, lo, hi, w, P, A, types, qidx, tip, max_iters, 0.1 * pos_tol, 0.1 * rot_tol, ws)
    if gain > 0.0 and pos < pos_tol and ang < rot_tol:
        J, H, z, qn, step, L = f[3], f[11], f[18], f[19], f[14], f[13]
        lam_n = 1e-6
        for i in range(n):
            for j in range(n):
                s = 0.0
                for r in range(6):
                    s += J[r, i] * w[r] * J[r, j]
                H[i, j] = s
            H[i, i] += lam_n
            z[i] = pull[i] - q[i]
        idx = ws[1][6]
        for i in range(n):
            idx[i] = i
        chol_solve(H, z, idx, n, L, step)
        for i in range(n):
            qn[i] = min(max(q[i] + gain * lam_n * step[i], lo[i]), hi[i])
        pos2, ang2, it2 = _lm(qn, target, lo, hi, w, P, A, types, qidx, tip, 3, 0.1 * pos_tol, 0.1 * rot_tol, ws)
        it += it2
        if pos2 < pos_tol and ang2 < rot_tol:
            for i in range(n):
                q[i] = qn[i]
            pos, ang = pos2, ang2
    return pos, ang, it


@njit(cache=True)
def nearest_turn(q, prev, lower, upper):
    """Shift each unbounded joint of q (lower -inf, upper +inf: a continuous joint) by whole turns to the angle
    nearest prev (same pose, no 2 pi jump in the trajectory)."""
    for i in range(q.shape[0]):
        if lower[i] == -np.inf and upper[i] == np.inf:
            q[i] -= 2.0 * np.pi * np.round((q[i] - prev[i]) / (2.0 * np.pi))


@njit(cache=True)
def solve_range(targets, start, stop, q_prev, seeds, lower, upper, vstep, w, P, A, types, qidx, tip,
                max_iters, pos_tol, rot_tol, posture, posture_gain, smooth_gain, restart_interval,
                out_q, out_pos, out_rot, out_it):  # fmt: skip
    """Frames [start, stop) warm-started from q_prev (n,); restarts from ``seeds`` (S, n) where a frame fails.

    vstep (n,): max |q_t - q_{t-1}| (inf = no velocity limit; frame 0 ignores it). A frame whose warm start
    fails tries every seed (clipped into its box) and keeps the converged solution closest to q_prev (continuous
    joints moved by whole turns next to q_prev first, see nearest_turn); if
    none converges the warm-started best effort is kept (continuity on unreachable stretches), except on
    frame 0 (q_prev = the caller's q_init) where the smallest residual wins. After a frame whose restarts
    all fail, failing frames skip restarts for ``restart_interval`` frames unless their residual cost is
    below a quarter of that frame's (the situation changed). The null-space step pulls towards
    (posture_gain * posture + smooth_gain * q_{t-1}) / (posture_gain + smooth_gain).
    """
    n = q_prev.shape[0]
    ws = workspace(n, types.shape[0])
    lo, hi, qs, q, pull = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    prev = q_prev.copy()
    gain = min(1.0, posture_gain + smooth_gain)
    stale = -1  # frames since restarts last failed (-1: they did not, or a frame converged since)
    failed_cost = 0.0  # residual cost of the frame whose restarts failed
    for t in range(start, stop):
        for i in range(n):
            pull[i] = (posture_gain * posture[i] + smooth_gain * prev[i]) / max(posture_gain + smooth_gain, 1e-300)
            if t == 0:
                lo[i], hi[i] = lower[i], upper[i]
            else:
                lo[i] = max(lower[i], prev[i] - vstep[i])
                hi[i] = min(upper[i], prev[i] + vstep[i])
            q[i] = prev[i]
        pos, ang, it = solve_frame(q, targets[t], lo, hi, w, P, A, types, qidx, tip, max_iters, pos_tol, rot_tol, pull, gain, ws)
        ok = pos < pos_tol and ang < rot_tol
        if ok:
            stale = -1
        elif stale >= 0 and stale < restart_interval and w[0] * pos * pos + w[3] * ang * ang >= 0.25 * failed_cost:
            stale += 1
        else:
            best_d = 0.0
            for i in range(n):
                best_d += (q[i] - prev[i]) ** 2
            for s in range(seeds.shape[0]):
                for i in range(n):
                    qs[i] = seeds[s, i]
                p2, a2, i2 = solve_frame(
                    qs, targets[t], lo, hi, w, P, A, types, qidx, tip, max_iters, pos_tol, rot_tol, pull, gain, ws
                )
                it += i2
                nearest_turn(qs, prev, lower, upper)
                ok2 = p2 < pos_tol and a2 < rot_tol
                d2 = 0.0
                for i in range(n):
                    d2 += (qs[i] - prev[i]) ** 2
                smaller = w[0] * p2 * p2 + w[3] * a2 * a2 < w[0] * pos * pos + w[3] * ang * ang
                if (ok2 and (not ok or d2 < best_d)) or (t == 0 and not ok and not ok2 and smaller):
                    for i in range(n):
                        q[i] = qs[i]
                    pos, ang, ok, best_d = p2, a2, ok2, d2
            stale = -1 if ok else 0
            failed_cost = w[0] * pos * pos + w[3] * ang * ang
        for i in range(n):
            out_q[t, i] = q[i]
            prev[i] = q[i]
        out_pos[t] = pos
        out_rot[t] = ang
        out_it[t] = it
