"""Sequence IK anchored at the grasp: solve forward from the anchor frame and backward to the start.

A human hand starts near the human's body, which is where the robot base stands (behind the object
along -y), so the first frames of a demo are often reachable only in contorted configurations or not
at all. Warm-starting the whole sequence from such a frame can trap every later frame in that
configuration under the velocity limits. The anchor (by default the frame nearest the canonical
origin: the object at the first grasp, which the base placement keeps in reach) is solved first
from the home posture; the frames after it are solved forward from there, the frames before it backward
(time-reversed, the same velocity limits), so unreachable approach frames are flagged without spoiling
the grasp and carry.
"""

from __future__ import annotations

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
