"""solve_sequence / solve_pose: validate inputs, run the chosen backend, check and flag every frame."""

from __future__ import annotations

import time
import warnings
from typing import TYPE_CHECKING, Any

import numpy as np

from rwsdk.errors import ShapeError, ValidationError
from rwsdk.ik.options import IKOptions, IKResult

if TYPE_CHECKING:
    from rwsdk.kinematics.model import RobotModel


def _targets(targets: Any) -> np.ndarray:
    from rwsdk.core.validation import check_finite, check_poses

    T = np.asarray(targets, dtype=float)
    if T.ndim != 3 or T.shape[1:] != (4, 4) or len(T) == 0:
        raise ShapeError("targets", "(T, 4, 4) TCP poses with T >= 1", f"shape {T.shape}")
    check_finite("targets", T)
    check_poses("targets", T)
    return T


def _q_init(model: RobotModel, q_init: Any) -> np.ndarray:
    if q_init is None:
        return model.neutral()
    q = model.check_q(q_init, "q_init")
    if not model.within_limits(q, tol=1e-9):
        warnings.warn(f"q_init is outside the joint limits of {model.name}; clipped into them", UserWarning, stacklevel=3)
    return np.clip(q, model.lower, model.upper)


def solve_sequence(
    model: RobotModel,
    targets: Any,
    *,
    backend: str = "builtin",
    q_init: Any = None,
    options: IKOptions | None = None,
) -> IKResult:
    """Joint trajectory reaching TCP poses ``targets`` (T, 4, 4) [caller frame], warm-started frame to frame.

    Args:
        model: the robot.
        targets: (T, 4, 4) TCP target poses in the frame of ``model.base_pose`` (the caller frame).
        backend: ``"builtin"``, ``"pink"``, ``"mink"`` or ``"placo"`` (see :func:`rwsdk.ik.backends.available_backends`).
        q_init: (n,) start configuration for the first frame (default ``model.neutral()``); clipped into limits.
        options: weights, tolerances, limits (default :class:`IKOptions()`).

    Returns:
        IKResult with q always inside the joint limits; frames that miss the tolerances have
        ``converged`` False and their residuals; self-colliding frames are flagged.

    Raises:
        ShapeError / NonFiniteError / RotationError: bad targets or q_init.
        BackendUnavailableError: the backend is missing or cannot handle this model.
    """
    from rwsdk.conventions import pose_errors
    from rwsdk.ik.backends import get_backend

    start = time.perf_counter()
    options = options or IKOptions()
    T = _targets(targets)
    q0 = _q_init(model, q_init)
    if options.posture is not None and len(options.posture) != model.nq:
        raise ValidationError("IKOptions.posture", f"({model.nq},) joint vector", f"length {len(options.posture)}")
    mod = get_backend(backend, model)
    out = mod.solve(model, T, q0, options)
    q = np.clip(out.q, model.lower, model.upper)
    pos, rot, collision = out.pos_err, out.rot_err, out.self_collision
    if not np.array_equal(q, out.q):  # an adapter left the box: report residuals and collisions of the clipped q
        (pos, rot), collision = pose_errors(model.fk_batch(q), T), None
    checked = options.avoid_self_collision and model.has_collision_geometry
    if collision is None:
        collision = np.array([model.self_collision(x) for x in q]) if checked else np.zeros(len(q), dtype=bool)
    seconds = time.perf_counter() - start
    converged = (pos < options.pos_tol) & (rot < options.rot_tol)
    return IKResult(
        q=q, pos_err=np.asarray(pos, float), rot_err=np.asarray(rot, float), converged=converged,
        iterations=np.asarray(out.iterations, dtype=np.int64), backend=backend, seconds=seconds,
        self_collision=np.asarray(collision, bool), collision_checked=bool(checked), model=model, targets=T, options=options,
    )  # fmt: skip


def solve_pose(
    model: RobotModel, target: Any, q_init: Any = None, options: IKOptions | None = None, *, backend: str = "builtin"
) -> tuple[np.ndarray, float, float, bool]:
    """One TCP pose (4, 4): returns (q (n,), pos_err [m], rot_err [rad], converged). Same rules as solve_sequence."""
    target = np.asarray(target, dtype=float)
    if target.shape != (4, 4):
        raise ShapeError("target", "(4, 4) TCP pose", f"shape {target.shape}")
    res = solve_sequence(model, target[None], backend=backend, q_init=q_init, options=options)
    return res.q[0], float(res.pos_err[0]), float(res.rot_err[0]), bool(res.converged[0])
