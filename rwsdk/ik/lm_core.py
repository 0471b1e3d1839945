"""The compiled solver core the three embodiment kinds share: one damped, box-constrained Levenberg-Marquardt step.

Every kind's solver is Levenberg-Marquardt on its own weighted residuals (the "tasks": the arm's TCP pose, the
hand's keypoint vectors and penetration terms, the humanoid's body points, feet, floor and self-collision
pairs), built into normal equations ``H = J^T W J``, ``g = -J^T W e`` by the kind's compiled terms. The step
from there is the same for all of them, :func:`box_step`::

    dq = argmin 0.5 dq^T (H + lam D) dq - g^T dq   s.t.   lo <= x + dq <= hi

with ``D = I`` (arm, humanoid) or ``D = I + diag(H)`` (hand, Marquardt's scaling), solved exactly by the
primal active-set :func:`rwsdk.ik.box_qp.box_qp` (Cholesky on the free coordinates, :func:`~rwsdk.ik.box_qp.chol_solve`).
A coordinate without a bound (the humanoid's floating base) has ``lo = -inf``, ``hi = +inf``. So every
kind stays inside its joint box (position limits intersected with a velocity window) the same way, by
construction, and never by clipping an unconstrained step.

What stays kind-specific, in each kind's loop (measured, see docs/ik.md "One solver core"): the residual terms,
the damping schedule (the arm's ``lam = mu |e|_W^2``, the hand's retries at x10, the humanoid's
``damping + error_damping |e|^2 + mu``), the humanoid's floor active set and trust region, and each kind's
stopping rule.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rwsdk.ik.box_qp import box_qp


@njit(cache=True)
def step_workspace(n):
    """Work arrays of :func:`box_step` for n coordinates: (H damped, L, x, rf, p, grad, idx, fixed, side)."""
    return (np.empty((n, n)), np.empty((n, n)), np.empty(n), np.empty(n), np.empty(n), np.empty(n),
            np.empty(n, dtype=np.int64), np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.int8))  # fmt: skip


@njit(cache=True)
def box_step(H, g, lam, marquardt, x, lo, hi, dq, sw, overwrite):
    """The damped box-constrained step (module docstring) into ``dq`` (n,); ``x`` must lie in [lo, hi].

    ``H`` (n, n) symmetric positive semi-definite and ``g`` (n,) are not modified (the damped copy is
    ``sw[0]``) unless ``overwrite``: the damping is then added to H's diagonal in place (for a caller
    that rebuilds H every iteration). The arm's kernel writes this in-place form out (damping, then
    :func:`~rwsdk.ik.box_qp.box_qp`): through this call its whole solve took 8-15 % longer (docs/ik.md). Returns False when the
    damped matrix is not positive definite (dq is then unusable: the caller rejects the step and raises
    the damping).
    """
    n = x.shape[0]
    if overwrite:
        for i in range(n):
            H[i, i] += lam * (1.0 + H[i, i]) if marquardt else lam
        return box_qp(H, g, x, lo, hi, dq, sw)
    Hd = sw[0]
    for i in range(n):
        for j in range(n):
            Hd[i, j] = H[i, j]
        Hd[i, i] += lam * (1.0 + H[i, i]) if marquardt else lam
    return box_qp(Hd, g, x, lo, hi, dq, sw)
