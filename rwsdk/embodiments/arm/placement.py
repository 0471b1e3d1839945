"""Per-demo base placement for small arms: where around the object the base stands for this demo.

A large arm reaches the whole pick-and-place workspace from the spec's base pose. A small one (the
SO-100: about 0.3 m reach, a 5-DoF wrist) does not: a demo that places the object 20 cm towards the
robot puts it on the robot's own base, one that places it 20 cm away puts it out of reach. With
``[base].placement = "around_object"`` the spec's base pose is a nominal one; for each demo the base is
turned about the canonical z axis through the origin (the object at the first grasp) by the yaw that
lets the arm reach the most *key frames* (the final approach and the hold) without self-collision (on the
TACO take the spec yaw reached every key frame of the Panda folded onto its own link 1), keeping the held ones at
least ``[base].keep_out`` from the base origin, the smallest |yaw| on ties.
Each candidate is scored by a real IK solve of the key frames from the home posture (no velocity
limits), so the placement is what the arm's kinematics say, not a guessed radius. The yaw chosen and the
base pose are recorded in the trajectory's metadata (``base_yaw_rad``, ``base_pose``): the simulator
and every consumer of the trajectory must place the robot there.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import make_pose, rot_z

if TYPE_CHECKING:
    from rwsdk.ik import IKOptions
    from rwsdk.kinematics import RobotModel

YAW_STEP = np.deg2rad(15.0)  # [rad] spacing of the candidate yaws over the full circle
KEY_FRAMES = 24  # at most this many key frames are solved per candidate
APPROACH_FRAMES = 10  # valid frames before the first closed frame that count as the final approach


def yaw_pose(yaw: float) -> NDArray[np.float64]:
    """(4, 4) pose: rotation by ``yaw`` [rad] about the canonical z axis through the origin."""
    return make_pose(rot_z(yaw), np.zeros(3))


def key_frames(valid: NDArray[np.bool_], closure: NDArray[np.float64]) -> NDArray[np.int64]:
    """Indices of the frames a placement must reach: valid frames with closure >= 0.5 (the hold) and the
    :data:`APPROACH_FRAMES` valid frames before the first of them, evenly thinned to :data:`KEY_FRAMES`.
    All valid frames (thinned) when the gripper never closes."""
    idx = np.flatnonzero(valid)
    closed = idx[closure[idx] >= 0.5]
    if closed.size:
        first = int(np.searchsorted(idx, closed[0]))
        idx = np.union1d(idx[max(0, first - APPROACH_FRAMES) : first], closed)
    if idx.size > KEY_FRAMES:
        idx = idx[np.round(np.linspace(0, idx.size - 1, KEY_FRAMES)).astype(int)]
    return idx


def choose_yaw(
    model: RobotModel,
    targets_for: Callable[[float], NDArray[np.float64]],
    keys: NDArray[np.int64],
    q_home: NDArray[np.float64],
    backend: str,
    options: IKOptions,
    keep_out: float = 0.0,
    carried: NDArray[np.bool_] | None = None,
) -> tuple[float, int]:
    """The base yaw [rad] reaching the most key frames, and that count.

    A key frame counts when its IK converges to a configuration free of self-collision and, if it is ``carried``
    (a bool per key frame: the gripper is closed on the object, closure >= 0.95), its TCP target is at least
    ``keep_out`` [m] (horizontally) from the base origin: the object must not be carried into the robot's own base.
    Turning the base by ``yaw`` about the canonical z axis is the same as turning the targets by ``-yaw`` for the
    nominally placed ``model``, which is what is solved (re-placing a model reloads it).

    Args:
        model: the arm's model at the spec's (nominal) base pose.
        targets_for: maps a yaw to the (T, 4, 4) TCP targets of the demo turned by ``-yaw``, expressed for
            ``model`` (orientation tasks such as the pan-plane projection depend on the placement).
        keys: frame indices to solve (see :func:`key_frames`).
        q_home: (n,) start posture of each candidate solve.
        backend, options: the IK backend and options (velocity limits are switched off here).
    """
    from rwsdk.ik import solve_sequence

    opts = dataclasses.replace(options, dt=None)
    # integer multiples of the step, so the spec's own yaw is exactly 0.0 (np.arange(-pi, pi, step) gave 1.8e-15)
    steps = round(np.pi / YAW_STEP)
    yaws = sorted((k * YAW_STEP for k in range(-steps, steps)), key=lambda y: (abs(y), y))
    best_score, best_yaw = -1, 0.0
    for yaw in yaws:
        targets = targets_for(float(yaw))[keys]
        res = solve_sequence(model, targets, backend=backend, q_init=q_home, options=opts)
        clear = np.linalg.norm(targets[:, :2, 3] - model.base_pose[:2, 3], axis=1) >= keep_out
        if carried is not None:
            clear |= ~carried
        score = int((res.converged & clear & ~res.self_collision).sum())
        if score > best_score:
            best_score, best_yaw = score, float(yaw)
        if score == len(keys):
            break
    return best_yaw, best_score
