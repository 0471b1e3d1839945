"""Did the simulated object follow the human's object while held? (The real-capture success criterion.)

For each hold run (consecutive trajectory frames of the hold mask, :func:`rwsdk_mujoco.simulator._hold_mask`):

- *end of the hold*: the simulated object's pose at the run's last frame against the human's object pose at the
  demo frame that trajectory frame plays (``source`` frames: retimed trajectories play the demo slower), position
  within ``pos_tol`` and, when ``hold_rot_tol`` is set, rotation within it;
- *lifted while held*: where the human's object rises by more than ``LIFT_MIN`` during the run (a carry, not a
  push along the table), the simulated object must rise by at least ``lift_ratio`` of the human's rise.

A replay whose object is left on the table while the human carried it can still end where the human put it down
(the TACO take: the roller goes back where it started); the final-pose check alone calls that a success, this one
does not.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from rwsdk.conventions import rotation_angle

LIFT_MIN = 0.02  # [m] a human object rising less than this during a hold was pushed or slid, not carried


@dataclass(frozen=True)
class HoldFollow:
    """The follow check of one hold run (trajectory frames ``start`` .. ``end`` inclusive).

    Attributes:
        start, end: first and last trajectory frame of the run.
        pos_error: [m] simulated vs human object position at ``end``.
        rot_error: [rad] simulated vs human object rotation at ``end``.
        human_lift, sim_lift: [m] highest rise of the human's / simulated object above its height at ``start``.
        reason: why the run fails ("" when it passes).
    """

    start: int
    end: int
    pos_error: float
    rot_error: float
    human_lift: float
    sim_lift: float
    reason: str = ""

    def as_dict(self) -> dict[str, float | int | str]:
        return dataclasses.asdict(self)


def hold_runs(hold: np.ndarray) -> list[tuple[int, int]]:
    """(start, end) inclusive of each run of True in ``hold`` (T,) bool."""
    from rwsdk.core.runs import true_runs

    return [(a, b - 1) for a, b in true_runs(hold)]


def follow_checks(
    sim_poses: np.ndarray, human_poses: np.ndarray, source: np.ndarray, hold: np.ndarray,
    pos_tol: float, hold_rot_tol: float | None, lift_ratio: float,
) -> list[HoldFollow]:  # fmt: skip
    """One :class:`HoldFollow` per hold run.

    Args:
        sim_poses: (T, 4, 4) simulated object poses per trajectory frame [m].
        human_poses: (F, 4, 4) the demo's object poses per demo frame [m].
        source: (T,) int, the demo frame each trajectory frame plays.
        hold: (T,) bool hold mask.
    """
    out = []
    for a, b in hold_runs(hold):
        human = human_poses[source[a : b + 1]]
        sim = sim_poses[a : b + 1]
        pos = float(np.linalg.norm(sim[-1, :3, 3] - human[-1, :3, 3]))
        rot = float(rotation_angle(human[-1, :3, :3].T @ sim[-1, :3, :3]))
        h_lift = float(human[:, 2, 3].max() - human[0, 2, 3])
        s_lift = float(sim[:, 2, 3].max() - sim[0, 2, 3])
        reason = ""
        if h_lift > LIFT_MIN and s_lift < lift_ratio * h_lift:
            reason = f"not lifted while held: the object rose {s_lift:.3f} m, the human's {h_lift:.3f} m"
        elif pos > pos_tol or (hold_rot_tol is not None and rot > hold_rot_tol):
            reason = f"off the human's object at the end of the hold by {pos:.3f} m / {rot:.3f} rad"
        out.append(HoldFollow(a, b, pos, rot, h_lift, s_lift, reason))
    return out
