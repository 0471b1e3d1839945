"""Numba-compiled floating-base kinematics and the per-frame whole-body solve.

Pure array code over :class:`rwsdk.embodiments.humanoid.flat.FlatHumanoid` (a tree of 1-DoF revolute joints under
a free root body). The state of one frame is the root pose (``p`` (3,) [m], ``R`` (3, 3)) in the world
and the joint angles ``q`` (J,) [rad]. Its tangent (nv = 6 + J) is ``[dp (world), dtheta (world), dq]``
with the update ``p += dp, R = exp(dtheta) R, q += dq``. ``tests/test_humanoid_solver.py`` checks FK
against Pinocchio and every Jacobian against finite differences of this update.

Frame layout of the flattened model (F = K + 2 C + 4 + S frames): the K body points, the sole corners of
the left then the right foot (C each), the left and right foot frames, the base frame, the torso frame,
then the S self-collision sphere centres.

Weights vector ``W`` (see :data:`rwsdk.embodiments.humanoid.flat.WEIGHT_FIELDS` for the order): base_rot,
torso_rot, foot, ground, posture, smooth, flat, ground_margin, damping, error_damping, max_step, tol,
self_collision, contact, penetration, grip.

Interaction (a carried object, :mod:`rwsdk.embodiments.humanoid.interaction`): the tuple ``inter`` = (hand
targets (2, 3) [m], hand in contact (2,) bool, object rotations (N, 3, 3) and positions (N, 3) in the world,
the objects' convex-hull planes (P, 4) ``[n, d]`` in their own frames (inside: ``n . y - d < 0``) and each
object's [start, stop) plane range (N, 2), the hand contact-point frames (2,), the frames checked against
penetration (M,), their radii (M,) [m] and which of them are pulled onto the surface this frame (M,) bool: the
fingertips of a hand in contact). A hand in contact gives 3 rows ``contact * (x_hand - target)``;
a checked point whose sphere is inside an object's hull gives the one-sided row ``penetration * sd`` with
``sd = max_i (n_i . R^T (x - p) - d_i) - radius`` (exact inside a convex hull); a pulled point outside every hull
gives ``grip * sd`` against the nearest one (the fingertip onto the surface). No object and no contact:
no rows, so object-free solves are unchanged.

Self-collision: the frames after the torso are sphere centres (S of them) bounding the model's
collision geometry, then one bounding sphere per geometry (the broad phase: a geometry pair's sphere
pairs are looked at only when their bounding spheres overlap); ``pairs`` (P, 2) index those frames and
``pair_d`` (P,) [m] is the distance they must keep (:meth:`rwsdk.embodiments.humanoid.spheres.SelfSpheres.distances`).
A pair closer than that gives the one-sided residual ``self_collision * (|c_a - c_b| - d)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rwsdk.ik.lm_core import box_step, step_workspace
from rwsdk.kinematics.rotation_kernels import exp3, jr_inv, log3
from rwsdk.kinematics.tree_kernels import joint_frames

_BASE_ROT, _TORSO_ROT, _FOOT, _GROUND, _POSTURE, _SMOOTH, _FLAT, _MARGIN, _DAMP, _EDAMP, _MAX_STEP, _TOL, _SELF = range(13)
_CONTACT, _PEN, _GRIP = 13, 14, 15


@njit(cache=True)
def _compose(Ra, pa, Rb, pb, R_out, p_out):
    """(R_out, p_out) = (Ra, pa) * (Rb, pb): R_out = Ra Rb, p_out = Ra pb + pa (explicit loops: no allocation)."""
    for r in range(3):
        p_out[r] = Ra[r, 0] * pb[0] + Ra[r, 1] * pb[1] + Ra[r, 2] * pb[2] + pa[r]
        for c in range(3):
            R_out[r, c] = Ra[r, 0] * Rb[0, c] + Ra[r, 1] * Rb[1, c] + Ra[r, 2] * Rb[2, c]


@njit(cache=True)
def forward(p0, R0, q, parents, placements, axes, fjoint, frot, ftrans, n_full=-1):
    """World joint rotations (J, 3, 3), joint origins (J, 3), world joint axes (J, 3), frame rotations
    (F, 3, 3) and frame positions (F, 3) [m] of the state (p0, R0, q).

    ``n_full`` >= 0: frames from that index on get their position only (their rotation is left unset): the
    self-collision sphere centres, which need no orientation and are most of the frames.
    """
    Rl, pl = joint_frames(q, parents, placements, axes)  # in the root body's frame
    J = q.shape[0]
    Rj = np.empty((J, 3, 3))
    pj = np.empty((J, 3))
    zj = np.empty((J, 3))
    for j in range(J):
        _compose(R0, p0, Rl[j], pl[j], Rj[j], pj[j])
        for r in range(3):  # the axis is fixed by its own rotation
            zj[j, r] = Rj[j, r, 0] * axes[j, 0] + Rj[j, r, 1] * axes[j, 1] + Rj[j, r, 2] * axes[j, 2]
    F = fjoint.shape[0]
    Rf = np.empty((F, 3, 3))
    pf = np.empty((F, 3))
    full = F if n_full < 0 else min(n_full, F)
    for f in range(full):
        j = fjoint[f]
        if j < 0:
            _compose(R0, p0, frot[f], ftrans[f], Rf[f], pf[f])
        else:
            _compose(Rj[j], pj[j], frot[f], ftrans[f], Rf[f], pf[f])
    for f in range(full, F):
        j = fjoint[f]
        Rb, pb = (R0, p0) if j < 0 else (Rj[j], pj[j])
        t = ftrans[f]
        for r in range(3):
            pf[f, r] = Rb[r, 0] * t[0] + Rb[r, 1] * t[1] + Rb[r, 2] * t[2] + pb[r]  # as _compose
    return Rj, pj, zj, Rf, pf


@njit(cache=True)
def _jac(f, pf, p0, pj, zj, fjoint, anc, nv, lin, ang):
    """World linear and angular Jacobians (3, nv) of frame ``f``, written into ``lin`` and ``ang``."""
    lin[:, :] = 0.0
    ang[:, :] = 0.0
    x = pf[f]
    d0, d1, d2 = x[0] - p0[0], x[1] - p0[1], x[2] - p0[2]
    for r in range(3):
        lin[r, r] = 1.0
        ang[r, 3 + r] = 1.0
    lin[1, 3], lin[2, 3] = -d2, d1  # e_k x d
    lin[0, 4], lin[2, 4] = d2, -d0
    lin[0, 5], lin[1, 5] = -d1, d0
    j = fjoint[f]
    if j < 0:
        return
    for a in range(pj.shape[0]):
        if anc[j, a]:
            z = zj[a]
            e0, e1, e2 = x[0] - pj[a, 0], x[1] - pj[a, 1], x[2] - pj[a, 2]
            lin[0, 6 + a] = z[1] * e2 - z[2] * e1
            lin[1, 6 + a] = z[2] * e0 - z[0] * e2
            lin[2, 6 + a] = z[0] * e1 - z[1] * e0
            ang[0, 6 + a], ang[1, 6 + a], ang[2, 6 + a] = z[0], z[1], z[2]


@njit(cache=True)
def _rot_rows(f, Rf, target, scale, ang, e, Jm, row):
    """Rows ``row:row+3``: scale * log3(target^T R_f) and its Jacobian (local frame of the target)."""
    err = log3(target.T @ Rf[f])
    Jl = jr_inv(err) @ Rf[f].T @ ang
    for r in range(3):
        e[row + r] = scale[r] * err[r]
        Jm[row + r] = scale[r] * Jl[r]


@njit(cache=True)
def _sole_centre(s, K, C, foot_f, pf, Rf, feet, floor, p0, pj, zj, fjoint, anc, nv, lin, ang):
    """Contact point of locked foot ``s`` (3,), its target (3,) and, left in ``lin``, its Jacobian (3, nv)
    (``ang`` is scratch).

    x, y: the sole centre (mean of the C corners), held where the lock ``feet[s]`` puts it (a sole
    tilting about its centre does not slide); z: the lowest corner, held on the floor (a flat sole's
    centre is then on the floor; a sole that cannot lie flat, e.g. H1's without ankle roll, rests on its
    edge instead of being pulled into the floor that the floor rows push it out of).
    """
    centre = np.zeros(3)
    acc = np.zeros((3, nv))
    low, low_z = 0, np.inf
    for i in range(C):
        c = K + s * C + i
        centre += pf[c]
        if pf[c, 2] < low_z:
            low, low_z = c, pf[c, 2]
        _jac(c, pf, p0, pj, zj, fjoint, anc, nv, lin, ang)
        acc += lin
    centre /= C
    local = Rf[foot_f].T @ (centre - pf[foot_f])  # constant: the corners are rigid with the foot frame
    target = feet[s, :3, 3] + feet[s, :3, :3] @ local
    _jac(low, pf, p0, pj, zj, fjoint, anc, nv, lin, ang)
    lin[0] = acc[0] / C
    lin[1] = acc[1] / C
    centre[2], target[2] = low_z, floor
    return centre, target


@njit(cache=True)
def _hull_depth(x, R, p, planes, a, b):
    """Signed distance bound of point ``x`` (3,) to the convex hull planes ``planes[a:b]`` of an object at (R, p):
    max_i (n_i . R^T (x - p) - d_i) (negative inside, exact there) and the arg-max plane."""
    best, arg = -np.inf, a
    for i in range(a, b):
        v = 0.0
        for r in range(3):
            v += planes[i, r] * (R[0, r] * (x[0] - p[0]) + R[1, r] * (x[1] - p[1]) + R[2, r] * (x[2] - p[2]))
        v -= planes[i, 3]
        if v > best:
            best, arg = v, i
    return best, arg


@njit(cache=True)
def stack(p0, R0, q, kin, K, C, pts, wts, base_R, has_base, torso_R, has_torso, feet, has_foot, floor, inter, W):
    """Task residuals (m,), their Jacobian (m, nv), swing/contact sole-corner heights above the floor
    (minus the margin for a swing foot) (2 C,) and their Jacobian rows (2 C, nv).

    Tasks: weighted point positions, base and torso orientation, contact feet (position, yaw held,
    roll and pitch softer by ``flat``), self-collision sphere pairs closer than their radii (one row
    each), the interaction rows (hands in contact, points inside an object; module docstring). Smoothness and
    posture are diagonal and added by the solve.
    """
    parents, placements, axes, anc, fjoint, frot, ftrans, pairs, pair_d, gpairs, gpair_d, granges = kin
    hand_t, hand_on, obj_R, obj_p, planes, prange, hand_f, checks, check_r, check_pull = inter
    J = q.shape[0]
    nv = 6 + J
    _Rj, pj, zj, Rf, pf = forward(p0, R0, q, parents, placements, axes, fjoint, frot, ftrans, K + 2 * C + 4)
    close = np.zeros(pairs.shape[0], np.bool_)
    n_close = 0
    if W[_SELF] > 0.0:
        for g in range(gpairs.shape[0]):  # broad phase: the geometries' bounding spheres
            a, b = gpairs[g, 0], gpairs[g, 1]
            d0, d1, d2 = pf[a, 0] - pf[b, 0], pf[a, 1] - pf[b, 1], pf[a, 2] - pf[b, 2]
            if d0 * d0 + d1 * d1 + d2 * d2 >= gpair_d[g] * gpair_d[g]:
                continue
            for k in range(granges[g, 0], granges[g, 1]):
                a, b = pairs[k, 0], pairs[k, 1]
                d0, d1, d2 = pf[a, 0] - pf[b, 0], pf[a, 1] - pf[b, 1], pf[a, 2] - pf[b, 2]
                if d0 * d0 + d1 * d1 + d2 * d2 < pair_d[k] * pair_d[k]:
                    close[k] = True
                    n_close += 1
    n_obj, n_chk = prange.shape[0], checks.shape[0]
    pen_sd = np.zeros(n_obj * n_chk)
    pen_arg = np.zeros(n_obj * n_chk, np.int64)
    n_pen = 0
    if W[_PEN] > 0.0:
        for o in range(n_obj):
            for c in range(n_chk):
                sd, arg = _hull_depth(pf[checks[c]], obj_R[o], obj_p[o], planes, prange[o, 0], prange[o, 1])
                sd -= check_r[c]
                if sd < 0.0:
                    pen_sd[o * n_chk + c], pen_arg[o * n_chk + c] = sd, arg
                    n_pen += 1
    pull_sd = np.zeros(n_chk)
    pull_o = np.full(n_chk, -1, np.int64)
    pull_arg = np.zeros(n_chk, np.int64)
    n_pull = 0
    if W[_GRIP] > 0.0 and n_obj > 0:
        for c in range(n_chk):
            if check_pull[c]:
                best = np.inf
                for o in range(n_obj):
                    sd, arg = _hull_depth(pf[checks[c]], obj_R[o], obj_p[o], planes, prange[o, 0], prange[o, 1])
                    sd -= check_r[c]
                    if sd < 0.0:  # inside one: the penetration row pushes it out
                        best = np.inf
                        break
                    if sd < best:
                        best, pull_o[c], pull_arg[c] = sd, o, arg
                if best < np.inf:
                    pull_sd[c] = best
                    n_pull += 1
                else:
                    pull_o[c] = -1
    n_hand = 0
    if W[_CONTACT] > 0.0:
        n_hand = int(hand_on[0]) + int(hand_on[1])
    m = n_close + n_pen + n_pull + 3 * n_hand
    for k in range(K):
        if wts[k] > 0.0:
            m += 3
    m += 3 * (int(has_base) + int(has_torso)) + 6 * (int(has_foot[0]) + int(has_foot[1]))
    e = np.zeros(m)
    Jm = np.zeros((m, nv))
    lin = np.empty((3, nv))
    ang = np.empty((3, nv))
    row = 0
    for k in range(K):
        wk = wts[k]
        if wk > 0.0:
            _jac(k, pf, p0, pj, zj, fjoint, anc, nv, lin, ang)
            for r in range(3):
                e[row + r] = wk * (pf[k, r] - pts[k, r])
                Jm[row + r] = wk * lin[r]
            row += 3
    base_f, torso_f = K + 2 * C + 2, K + 2 * C + 3
    if has_base:
        _jac(base_f, pf, p0, pj, zj, fjoint, anc, nv, lin, ang)
        _rot_rows(base_f, Rf, base_R, np.full(3, W[_BASE_ROT]), ang, e, Jm, row)
        row += 3
    if has_torso:
        _jac(torso_f, pf, p0, pj, zj, fjoint, anc, nv, lin, ang)
        _rot_rows(torso_f, Rf, torso_R, np.full(3, W[_TORSO_ROT]), ang, e, Jm, row)
        row += 3
    cz = np.empty(2 * C)
    cJ = np.empty((2 * C, nv))
    for s in range(2):
        foot_f = K + 2 * C + s
        if has_foot[s]:
            centre, target = _sole_centre(s, K, C, foot_f, pf, Rf, feet, floor, p0, pj, zj, fjoint, anc, nv, lin, ang)
            for r in range(3):  # the sole centre is held: a sole tilting about its centre does not slide
                e[row + r] = W[_FOOT] * (centre[r] - target[r])
                Jm[row + r] = W[_FOOT] * lin[r]
            _jac(foot_f, pf, p0, pj, zj, fjoint, anc, nv, lin, ang)
            tilt = np.array([W[_FOOT] * W[_FLAT], W[_FOOT] * W[_FLAT], W[_FOOT]])  # roll, pitch soft; yaw held
            _rot_rows(foot_f, Rf, np.ascontiguousarray(feet[s, :3, :3]), tilt, ang, e, Jm, row + 3)
            row += 6
        margin = 0.0 if has_foot[s] else W[_MARGIN]
        for i in range(C):
            c = K + s * C + i
            _jac(c, pf, p0, pj, zj, fjoint, anc, nv, lin, ang)
            cz[s * C + i] = pf[c, 2] - floor - margin
            cJ[s * C + i] = lin[2]
    if n_close:
        lin_b = np.empty((3, nv))
        for k in range(pairs.shape[0]):
            if close[k]:
                a, b = pairs[k, 0], pairs[k, 1]
                u = pf[a] - pf[b]
                dist = max(np.sqrt(u @ u), 1e-9)
                u /= dist
                _jac(a, pf, p0, pj, zj, fjoint, anc, nv, lin, ang)
                _jac(b, pf, p0, pj, zj, fjoint, anc, nv, lin_b, ang)
                e[row] = W[_SELF] * (dist - pair_d[k])
                for i in range(nv):
                    Jm[row, i] = W[_SELF] * (
                        u[0] * (lin[0, i] - lin_b[0, i]) + u[1] * (lin[1, i] - lin_b[1, i]) + u[2] * (lin[2, i] - lin_b[2, i])
                    )
                row += 1
    if n_hand:
        for s in range(2):
            if hand_on[s]:
                f = hand_f[s]
                _jac(f, pf, p0, pj, zj, fjoint, anc, nv, lin, ang)
                for r in range(3):
                    e[row + r] = W[_CONTACT] * (pf[f, r] - hand_t[s, r])
                    Jm[row + r] = W[_CONTACT] * lin[r]
                row += 3
    if n_pen:
        for o in range(n_obj):
            for c in range(n_chk):
                k = o * n_chk + c
                if pen_sd[k] < 0.0:
                    nw = obj_R[o] @ np.ascontiguousarray(planes[pen_arg[k], :3])  # the plane normal in the world
                    _jac(checks[c], pf, p0, pj, zj, fjoint, anc, nv, lin, ang)
                    e[row] = W[_PEN] * pen_sd[k]
                    for i in range(nv):
                        Jm[row, i] = W[_PEN] * (nw[0] * lin[0, i] + nw[1] * lin[1, i] + nw[2] * lin[2, i])
                    row += 1
    if n_pull:
        for c in range(n_chk):
            o = pull_o[c]
            if o >= 0:
                nw = np.zeros(3)  # the plane normal in the world
                for r in range(3):
                    for k in range(3):
                        nw[r] += obj_R[o, r, k] * planes[pull_arg[c], k]
                _jac(checks[c], pf, p0, pj, zj, fjoint, anc, nv, lin, ang)
                e[row] = W[_GRIP] * pull_sd[c]
                for i in range(nv):
                    Jm[row, i] = W[_GRIP] * (nw[0] * lin[0, i] + nw[1] * lin[1, i] + nw[2] * lin[2, i])
                row += 1
    return e, Jm, cz, cJ


@njit(cache=True)
def _regularizers(p0, R0, q, p_ref, R_ref, q_ref, q_home, W):
    """Smoothness residual (nv,) towards the reference state, its rotation block's Jacobian (3, 3), and
    the posture residual (J,) towards ``q_home``."""
    J = q.shape[0]
    rs = np.empty(6 + J)
    rs[:3] = W[_SMOOTH] * (p0 - p_ref)
    er = log3(R0 @ R_ref.T)
    rs[3:6] = W[_SMOOTH] * er
    rs[6:] = W[_SMOOTH] * (q - q_ref)
    return rs, jr_inv(-er), W[_POSTURE] * (q - q_home)


@njit(cache=True)
def cost(p0, R0, q, kin, K, C, pts, wts, base_R, has_base, torso_R, has_torso, feet, has_foot, floor, inter,
         p_ref, R_ref, q_ref, q_home, W):  # fmt: skip
    """0.5 |all weighted residuals|^2 of the state, the floor barrier included."""
    e, _, cz, _ = stack(p0, R0, q, kin, K, C, pts, wts, base_R, has_base, torso_R, has_torso, feet, has_foot, floor, inter, W)
    rs, _, rp = _regularizers(p0, R0, q, p_ref, R_ref, q_ref, q_home, W)
    c = e @ e + rs @ rs + rp @ rp
    for i in range(cz.shape[0]):
        if cz[i] < 0.0:
            c += (W[_GROUND] * cz[i]) ** 2
    return 0.5 * c


@njit(cache=True)
def _objective(e, rs, rp, cz, ground):
    """0.5 |residuals|^2 with the floor barrier (corners below the floor / margin)."""
    c = e @ e + rs @ rs + rp @ rp
    for i in range(cz.shape[0]):
        if cz[i] < 0.0:
            c += (ground * cz[i]) ** 2
    return 0.5 * c


@njit(cache=True)
def solve_frame(p0, R0, q0, kin, K, C, pts, wts, base_R, has_base, torso_R, has_torso, feet, has_foot, floor, inter,
                p_ref, R_ref, q_ref, q_home, lo, hi, W, max_iters):  # fmt: skip
    """Levenberg-Marquardt from (p0, R0, q0): returns (p, R, q, iterations).

    Each step solves (J^T J + S^T S + P^T P + lambda I) dx = -(...) with lambda = damping +
    error_damping |e|^2 + mu, adds the floor rows of the corners below the margin (or predicted to go
    below it: an active set within the step), keeps the joints in [lo, hi] exactly (the solver core's
    box-constrained step, :func:`rwsdk.ik.lm_core.box_step`; the root is unbounded) and limits the
    step norm to ``max_step``. A step that does not lower the objective is rejected and mu raised
    (x10, from 1e-3); an accepted one lowers mu (/3). Stops when the step is shorter than ``tol``.
    Without the acceptance test a leg stretched past its reach flips its knee between the two edges
    of the velocity window on alternate iterations.
    """
    J = q0.shape[0]
    nv = 6 + J
    p, R, q = p0.copy(), R0.copy(), q0.copy()
    for i in range(J):  # the start projected into the box: every returned state is within [lo, hi]
        q[i] = min(hi[i], max(lo[i], q[i]))
    sw = step_workspace(nv)
    x, lo_x, hi_x = np.zeros(nv), np.full(nv, -np.inf), np.full(nv, np.inf)  # the step's box; the root is free
    for i in range(J):
        x[6 + i], lo_x[6 + i], hi_x[6 + i] = q[i], lo[i], hi[i]
    g2 = W[_GROUND] * W[_GROUND]
    s2 = W[_SMOOTH] * W[_SMOOTH]
    p2 = W[_POSTURE] * W[_POSTURE]
    e, Jm, cz, cJ = stack(p, R, q, kin, K, C, pts, wts, base_R, has_base, torso_R, has_torso, feet, has_foot, floor, inter, W)
    rs, Jsr, rp = _regularizers(p, R, q, p_ref, R_ref, q_ref, q_home, W)
    f0 = _objective(e, rs, rp, cz, W[_GROUND])
    mu = 0.0
    iters = 0
    for _ in range(max_iters):
        iters += 1
        A = Jm.T @ Jm
        b = -(Jm.T @ e)
        for i in range(3):
            A[i, i] += s2
            b[i] -= W[_SMOOTH] * rs[i]
        Sr = Jsr.T @ Jsr
        gr = Jsr.T @ rs[3:6]
        for i in range(3):
            b[3 + i] -= W[_SMOOTH] * gr[i]
            for j in range(3):
                A[3 + i, 3 + j] += s2 * Sr[i, j]
        for i in range(J):
            A[6 + i, 6 + i] += s2 + p2
            b[6 + i] -= W[_SMOOTH] * rs[6 + i] + W[_POSTURE] * rp[i]
        lam = W[_DAMP] + W[_EDAMP] * (e @ e + rs @ rs + rp @ rp) + mu
        active = cz < 0.0
        dq = np.zeros(nv)
        ok = True
        for _ in range(4):  # floor active set
            Af, bf = A.copy(), b.copy()
            for c in range(cz.shape[0]):
                if active[c]:
                    nz = np.flatnonzero(cJ[c])
                    for i in nz:
                        ci = g2 * cJ[c, i]
                        bf[i] -= ci * cz[c]
                        for j in nz:
                            Af[i, j] += ci * cJ[c, j]
            ok = box_step(Af, bf, lam, False, x, lo_x, hi_x, dq, sw, True)  # Af is a fresh copy per pass
            if not ok:
                break
            pred = cz + cJ @ dq
            added = False
            for c in range(cz.shape[0]):
                if not active[c] and pred[c] < 0.0:
                    active[c] = True
                    added = True
            if not added:
                break
        if not ok:  # not positive definite after rounding: a rejected step
            mu = max(10.0 * mu, 1e-3)
            continue
        norm = np.sqrt(dq @ dq)
        if norm > W[_MAX_STEP]:  # trust region: a near-singular leg must not throw the solve away
            dq *= W[_MAX_STEP] / norm
            norm = W[_MAX_STEP]
        p_n = p + dq[:3]
        R_n = exp3(dq[3:6]) @ R
        q_n = np.empty(J)
        for i in range(J):
            q_n[i] = min(hi[i], max(lo[i], q[i] + dq[6 + i]))
        e_n, Jm_n, cz_n, cJ_n = stack(
            p_n, R_n, q_n, kin, K, C, pts, wts, base_R, has_base, torso_R, has_torso, feet, has_foot, floor, inter, W
        )
        rs_n, Jsr_n, rp_n = _regularizers(p_n, R_n, q_n, p_ref, R_ref, q_ref, q_home, W)
        f_n = _objective(e_n, rs_n, rp_n, cz_n, W[_GROUND])
        if f_n <= f0:
            p, R, q, e, Jm, cz, cJ, rs, Jsr, rp, f0 = p_n, R_n, q_n, e_n, Jm_n, cz_n, cJ_n, rs_n, Jsr_n, rp_n, f_n
            for i in range(J):
                x[6 + i] = q[i]
            mu /= 3.0
        else:
            mu = max(10.0 * mu, 1e-3)
        if norm < W[_TOL]:
            break
    return p, R, q, iters


@njit(cache=True)
def foot_miss(p0, R0, q, kin, K, C, feet, has_foot, floor, foot_tol):
    """True when a locked foot's sole centre is off its lock by more than ``foot_tol`` [m] or a sole
    corner is below the floor by more than 1 mm."""
    parents, placements, axes, anc, fjoint, frot, ftrans = kin[:7]
    _, pj, zj, Rf, pf = forward(p0, R0, q, parents, placements, axes, fjoint, frot, ftrans, K + 2 * C + 4)
    nv = 6 + q.shape[0]
    lin, ang = np.empty((3, nv)), np.empty((3, nv))
    for s in range(2):
        if has_foot[s]:
            centre, target = _sole_centre(s, K, C, K + 2 * C + s, pf, Rf, feet, floor, p0, pj, zj, fjoint, anc, nv, lin, ang)
            d = centre - target
            if np.sqrt(d @ d) > foot_tol:
                return True
        for i in range(C):
            if pf[K + s * C + i, 2] < floor - 0.001:
                return True
    return False


@njit(cache=True)
def pair_hits(qs, kin, first_sphere):
    """(P,) how many of the joint configurations ``qs`` (N, J) (root at the origin) bring each sphere pair
    of ``kin`` closer than its radius sum; ``first_sphere``: frame index of the first sphere."""
    parents, placements, axes, _, fjoint, frot, ftrans, pairs, pair_d = kin[:9]
    hits = np.zeros(pairs.shape[0], np.int64)
    p0 = np.zeros(3)
    R0 = np.eye(3)
    for n in range(qs.shape[0]):
        _, _, _, _, pf = forward(p0, R0, qs[n], parents, placements, axes, fjoint, frot, ftrans, first_sphere)
        for k in range(pairs.shape[0]):
            a, b = pairs[k, 0], pairs[k, 1]
            d0, d1, d2 = pf[a, 0] - pf[b, 0], pf[a, 1] - pf[b, 1], pf[a, 2] - pf[b, 2]
            if d0 * d0 + d1 * d1 + d2 * d2 < pair_d[k] * pair_d[k]:
                hits[k] += 1
    return hits
