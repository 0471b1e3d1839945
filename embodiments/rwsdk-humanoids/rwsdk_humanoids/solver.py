"""Whole-body floating-base IK: one damped Gauss-Newton (Levenberg-Marquardt) solve per frame.

Tasks, stacked as weighted residuals with analytic Pinocchio frame Jacobians:

- point positions (K targets, LOCAL_WORLD_ALIGNED linear Jacobians),
- base and torso orientation (log3 error, ``Jlog3`` times the LOCAL angular Jacobian),
- contact feet: position and yaw of the foot frame held, roll and pitch pulled flat with the softer
  weight ``foot * flat`` (a leg without ankle roll cannot always put its sole flat),
- the floor: one-sided, a sole corner below z = 0 (a swing foot's: below ``ground_margin``, so the
  last iterate does not sink in) gives a residual, handled as an active set within each step,
- posture (towards the standing posture) and smoothness (towards the previous frame).

Joint position limits intersected with the velocity window around the previous frame are enforced
on every step by clamping the violating joints to their bound and re-solving the rest (active-set
passes until no joint is added). Deterministic: no randomness, the previous frame is the warm start.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rwsdk_humanoids.model import HumanoidModel


@dataclass(frozen=True)
class FrameTargets:
    """Targets of one frame, in the world (canonical) frame.

    Attributes:
        points: (K, 3) [m] positions, one per body-map entry; weights: (K,) (0 = inactive).
        base_rot, torso_rot: (3, 3) rotation targets (None = no task).
        feet: two (4, 4) foot-frame poses or None per foot (None = the foot is not in contact).
        floor: [m] height of the floor (z).
    """

    points: NDArray[np.float64]
    weights: NDArray[np.float64]
    base_rot: NDArray[np.float64] | None
    torso_rot: NDArray[np.float64] | None
    feet: tuple[NDArray[np.float64] | None, NDArray[np.float64] | None]
    floor: float = 0.0


@dataclass(frozen=True)
class SolverWeights:
    """Task weights; ``ground_margin`` [m]; ``max_iters`` Gauss-Newton iterations per frame; LM lambda =
    ``damping + error_damping * |e|^2``; ``max_step``: largest step norm (trust region)."""

    base_rot: float = 2.0
    torso_rot: float = 1.0
    foot: float = 20.0
    ground: float = 50.0
    posture: float = 0.02
    smooth: float = 0.05
    flat: float = 0.2
    ground_margin: float = 0.005
    max_iters: int = 6
    damping: float = 1e-4
    error_damping: float = 1e-4
    max_step: float = 0.3
    tol: float = 1e-3


class WholeBodyIK:
    """Solves frames of one humanoid in sequence; ``solve(targets, q_prev, dt)`` -> (q (nq,), iterations)."""

    def __init__(self, hm: HumanoidModel, weights: SolverWeights):
        import pinocchio as pin

        self.pin, self.hm, self.w = pin, hm, weights
        self.nv = hm.model.nv

    def _rot_rows(self, fid: int, R_target: NDArray[np.float64], w: float) -> tuple[NDArray, NDArray]:
        pin, hm = self.pin, self.hm
        R_err = R_target.T @ hm.data.oMf[fid].rotation
        e = pin.log3(R_err)
        J = pin.Jlog3(R_err) @ pin.getFrameJacobian(hm.model, hm.data, fid, pin.LOCAL)[3:]
        return w * e, w * J

    def _stack(self, q: NDArray, t: FrameTargets, q_prev: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        """Weighted residuals (m,), Jacobian (m, nv), swing-sole corner heights above the margin (c,) and their rows (c, nv)."""
        pin, hm, w = self.pin, self.hm, self.w
        model, data = hm.model, hm.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        LWA = pin.LOCAL_WORLD_ALIGNED
        res, jac, cz, cj = [], [], [], []
        for k, fid in enumerate(hm.point_ids):
            wk = t.weights[k]
            if wk > 0:
                res.append(wk * (data.oMf[fid].translation - t.points[k]))
                jac.append(wk * pin.getFrameJacobian(model, data, fid, LWA)[:3])
        if t.base_rot is not None:
            r, J = self._rot_rows(hm.base_id, t.base_rot, w.base_rot)
            res.append(r), jac.append(J)
        if t.torso_rot is not None:
            r, J = self._rot_rows(hm.torso_id, t.torso_rot, w.torso_rot)
            res.append(r), jac.append(J)
        for side in (0, 1):
            pose = t.feet[side]
            fid = hm.foot_ids[side]
            if pose is not None:
                res.append(w.foot * (data.oMf[fid].translation - pose[:3, 3]))
                jac.append(w.foot * pin.getFrameJacobian(model, data, fid, LWA)[:3])
                r, J = self._rot_rows(fid, pose[:3, :3], 1.0)
                tilt = np.array([w.foot * w.flat, w.foot * w.flat, w.foot])  # roll, pitch (soft), yaw (held)
                res.append(tilt * r), jac.append(tilt[:, None] * J)
            margin = 0.0 if pose is not None else w.ground_margin
            for cid in hm.corner_ids[side]:
                cz.append(data.oMf[int(cid)].translation[2] - t.floor - margin)
                cj.append(pin.getFrameJacobian(model, data, int(cid), LWA)[2])
        dq_prev = pin.difference(model, q_prev, q)
        res.append(w.smooth * dq_prev)
        jac.append(w.smooth * np.eye(self.nv))
        post = np.zeros(self.nv)
        post[6:] = w.posture * (q[7:] - hm.q_home[7:])
        res.append(post)
        jac.append(np.diag(np.r_[np.zeros(6), np.full(self.nv - 6, w.posture)]))
        corner_z = np.array(cz)
        return np.concatenate(res), np.vstack(jac), corner_z, np.array(cj).reshape(len(cz), self.nv)

    def _clamped_step(self, A: NDArray, b: NDArray, q: NDArray, lo: NDArray, hi: NDArray) -> NDArray:
        """Step (nv,) solving A dq = b with the joints that would leave [lo, hi] clamped to their bound."""
        dq = np.linalg.solve(A, b)
        fixed = np.zeros(self.nv, bool)
        for _ in range(4):  # active set: clamp the violators, re-solve the rest, until none is added
            qa = q[7:] + dq[6:]
            over = ((qa < lo - 1e-12) | (qa > hi + 1e-12)) & ~fixed[6:]
            if not over.any():
                break
            fixed[6:] |= over
            dq[6:][fixed[6:]] = np.clip(qa, lo, hi)[fixed[6:]] - q[7:][fixed[6:]]
            free = ~fixed
            dq[free] = np.linalg.solve(A[np.ix_(free, free)], b[free] - A[np.ix_(free, fixed)] @ dq[fixed])
        return dq

    def cost(self, q: NDArray, t: FrameTargets, q_ref: NDArray) -> float:
        """0.5 |weighted residual|^2 at ``q`` (floor barrier included) with smoothness towards ``q_ref``."""
        e, _, cz, _ = self._stack(q, t, q_ref)
        return 0.5 * float(e @ e + (self.w.ground * np.minimum(cz, 0.0)) @ (self.w.ground * np.minimum(cz, 0.0)))

    def solve(
        self,
        t: FrameTargets,
        q_prev: NDArray[np.float64],
        dt: float | None,
        max_iters: int | None = None,
        q_ref: NDArray | None = None,
    ) -> tuple[NDArray, int]:
        """Solve one frame from warm start ``q_prev`` (nq,); ``dt`` [s] sets the velocity window (None: none)
        around ``q_ref`` (default ``q_prev``: the previous frame), which is also the smoothness reference."""
        pin, hm = self.pin, self.hm
        q_ref = q_prev if q_ref is None else q_ref
        lo, hi = hm.lower, hm.upper
        if dt is not None:
            lo = np.maximum(lo, q_ref[7:] - hm.velocity * dt)
            hi = np.minimum(hi, q_ref[7:] + hm.velocity * dt)
        q = q_prev.copy()
        iters = 0
        for _ in range(max_iters or self.w.max_iters):
            iters += 1
            e, J, cz, cJ = self._stack(q, t, q_ref)
            A0 = J.T @ J + (self.w.damping + self.w.error_damping * float(e @ e)) * np.eye(self.nv)
            b0 = -J.T @ e
            floor = cz < 0.0
            for _ in range(4):  # floor active set: corners below the margin, or predicted to go below it
                Jf = self.w.ground * cJ[floor]
                dq = self._clamped_step(A0 + Jf.T @ Jf, b0 - Jf.T @ (self.w.ground * cz[floor]), q, lo, hi)
                new = ~floor & (cz + cJ @ dq < 0.0)
                if not new.any():
                    break
                floor |= new
            norm = float(np.linalg.norm(dq))
            if norm > self.w.max_step:  # trust region: a near-singular leg must not throw the solve away
                dq *= self.w.max_step / norm
            q = pin.integrate(hm.model, q, dq)
            q[7:] = np.clip(q[7:], lo, hi)
            if np.linalg.norm(dq) < self.w.tol:
                break
        return q, iters
