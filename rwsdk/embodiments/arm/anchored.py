"""Sequence IK anchored at the grasp: solve forward from the anchor frame and backward to the start.

A human hand starts near the human's body, which is where the robot base stands (behind the object
along -y), so the first frames of a demo are often reachable only in contorted configurations or not
at all. Warm-starting the whole sequence from such a frame can trap every later frame in that
configuration under the velocity limits. The anchor (by default the frame nearest the canonical
origin: the object at the first grasp, which the base placement keeps in reach) is solved first
from the home posture; the frames after it are solved forward from there, the frames before it backward
(time-reversed, the same velocity limits), so unreachable approach frames are flagged without spoiling
the grasp and carry.

The configuration at the anchor fixes the IK branch of the whole sequence (shoulder, elbow and wrist sides of a
6-DoF arm; the self-motion of a 7-DoF one): the sequence follows it continuously under the velocity limits. Where
the branch reached from home folds the arm onto itself elsewhere in the take, :func:`anchor_alternatives` gives the
other collision-free branches at the anchor to solve from.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import ValidationError

if TYPE_CHECKING:
    from rwsdk.ik import IKOptions
    from rwsdk.kinematics import RobotModel


@dataclass(frozen=True)
class AnchoredSolution:
    """q (T, n), self_collision (T,), collision_checked, seconds [s] and iterations of both passes."""

    q: NDArray[np.float64]
    self_collision: NDArray[np.bool_]
    collision_checked: bool
    seconds: float
    iterations: int


def choose_anchor(targets: NDArray[np.float64], valid: NDArray[np.bool_]) -> int:
    """The valid frame whose target is nearest the canonical origin (the object at the first grasp).

    Args:
        targets: (T, 4, 4) TCP targets (canonical frame), NaN where not valid.
        valid: (T,) bool, at least one True. Ties go to the earliest frame.
    """
    idx = np.flatnonzero(valid)
    if idx.size == 0:
        raise ValidationError("anchor", "at least one valid frame", "none")
    return int(idx[np.argmin(np.linalg.norm(targets[idx, :3, 3], axis=1))])


def solve_anchored(
    model: RobotModel, targets: NDArray[np.float64], anchor: int, q_init: NDArray[np.float64], backend: str, options: IKOptions
) -> AnchoredSolution:
    """Solve finite targets (T, 4, 4): frames [anchor, T) forward from q_init, frames [0, anchor] backward.

    Raises:
        ValidationError: ``anchor`` is outside [0, T).
    """
    from rwsdk.ik import solve_sequence

    T = len(targets)
    if not 0 <= anchor < T:
        raise ValidationError("anchor", f"a frame index in [0, {T})", repr(anchor))
    fwd = solve_sequence(model, targets[anchor:], backend=backend, q_init=q_init, options=options)
    q = np.empty((T, model.nq))
    coll = np.zeros(T, bool)
    q[anchor:], coll[anchor:] = fwd.q, fwd.self_collision
    seconds, iters, checked = fwd.seconds, int(fwd.iterations.sum()), fwd.collision_checked
    if anchor > 0:
        back = solve_sequence(model, targets[anchor::-1], backend=backend, q_init=fwd.q[0], options=options)
        q[:anchor], coll[:anchor] = back.q[:0:-1], back.self_collision[:0:-1]
        seconds += back.seconds
        iters += int(back.iterations.sum())
    return AnchoredSolution(q, coll, checked, seconds, iters)


def anchor_alternatives(
    model: RobotModel, target: NDArray[np.float64], q_home: NDArray[np.float64], backend: str, options: IKOptions,
    samples: int = 64, distinct: float = 0.5,
) -> list[NDArray[np.float64]]:  # fmt: skip
    """Distinct collision-free configurations (n,) reaching ``target`` (4, 4), nearest ``q_home`` (n,) first.

    One single-frame solve (no velocity limits, no restarts) from each of ``samples`` configurations drawn
    uniformly in :meth:`rwsdk.kinematics.RobotModel.sampling_bounds` (``np.random.default_rng(options.seed)``:
    deterministic). Two solutions are the same branch when no joint differs by more than ``distinct`` [rad]
    modulo one turn (the same pose of the links: a joint with more than one turn of range reaches it twice); of
    those the one nearest ``q_home`` is kept. Converged, collision-free solutions only.
    """
    from rwsdk.ik import solve_sequence

    single = dataclasses.replace(options, dt=None, seeds=0)
    rng = np.random.default_rng(options.seed)
    kept: list[NDArray[np.float64]] = []
    for seed in rng.uniform(*model.sampling_bounds(), size=(samples, model.nq)):
        res = solve_sequence(model, target[None], backend=backend, q_init=seed, options=single)
        if not res.converged[0] or res.self_collision[0]:
            continue
        q = res.q[0]
        same = [i for i, k in enumerate(kept) if np.abs((q - k + np.pi) % (2 * np.pi) - np.pi).max() <= distinct]
        if not same:
            kept.append(q)
        elif np.linalg.norm(q - q_home) < np.linalg.norm(kept[same[0]] - q_home):
            kept[same[0]] = q
    return sorted(kept, key=lambda q: float(np.linalg.norm(q - q_home)))
