"""Limb-length scaling of human keypoints to a robot's proportions.

Each human joint hangs from a parent (``[body_map].<joint>.parent``); its target is the parent's
target plus the human segment scaled to the robot's segment length: ``t_c = t_p + s_c (h_c - h_p)``
with ``s_c = |r_c - r_p| / median_t |h_c - h_p|`` (robot lengths at the standing posture). The mid-hip
point is scaled about the floor point below the origin by the leg ratio ``s_leg`` (robot hip->knee->ankle->sole
over the human hip->knee->ankle->floor), so the floor maps to z = 0 (the caller adds the floor height
back) and the walked distance is in robot proportions; each hip's offset from the mid-hip is scaled
to the robot's hip half-width; the root (pelvis) target is the mid-hip target plus the robot's own
pelvis offset from its mid-hip (rotated by the base orientation target), because a human pelvis joint sits ~0.1 m above the
hips while a robot's pelvis frame is near hip height.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import ValidationError


def _length(a: NDArray, b: NDArray) -> float:
    return float(np.median(np.linalg.norm(a - b, axis=-1)))


def leg_length(points: NDArray[np.float64], names: tuple[str, ...], floor: float) -> float:
    """[m] mean over sides of hip->knee + knee->ankle + ankle height above ``floor`` (points (T, K, 3) or (K, 3))."""
    p = points if points.ndim == 3 else points[None]
    total = 0.0
    for side in ("left", "right"):
        h, k, a = (p[:, names.index(f"{side}_{j}")] for j in ("hip", "knee", "ankle"))
        total += _length(h, k) + _length(k, a) + float(np.median(a[:, 2]) - floor)
    return total / 2


def scale_keypoints(
    human: NDArray[np.float64],
    robot: NDArray[np.float64],
    names: tuple[str, ...],
    parents: tuple[str | None, ...],
    human_floor: float,
    robot_floor: float,
    base_rot: NDArray[np.float64],
) -> tuple[NDArray[np.float64], dict[str, float]]:
    """Scaled targets (T, K, 3) [m] and the scale factors used.

    Args:
        human: (T, K, 3) [m] human joints, z up; robot: (K, 3) [m] robot points at the standing posture.
        names, parents: the K joints and each one's parent (None for the root, which must come first).
        human_floor, robot_floor: [m] floor heights (z) of the human data and of the robot's standing soles.
        base_rot: (T, 3, 3) base orientation targets (the robot's pelvis offset from its mid-hip turns with it).
    """
    if parents[0] is not None:
        raise ValidationError("scale_keypoints.parents", "the root first (parent None)", repr(parents))
    s_leg = leg_length(robot, names, robot_floor) / leg_length(human, names, human_floor)
    out = np.empty_like(human)
    hips = [names.index("left_hip"), names.index("right_hip")]
    mid_h = human[:, hips].mean(axis=1)
    mid = np.empty_like(mid_h)
    mid[:, :2] = s_leg * mid_h[:, :2]
    mid[:, 2] = s_leg * (mid_h[:, 2] - human_floor)
    s_width = 0.5 * float(np.linalg.norm(robot[hips[0]] - robot[hips[1]])) / _length(human[:, hips[0]], mid_h)
    for k in hips:  # the hip offsets from the mid-hip take the robot's hip width
        out[:, k] = mid + s_width * (human[:, k] - mid_h)
    offset = robot[0] - robot[hips].mean(axis=0)  # the robot stands with its base frame upright at home
    out[:, 0] = out[:, hips].mean(axis=1) + base_rot @ offset
    scales = {"leg": s_leg, "hip_width": s_width}
    shoulders = [names.index(n) for n in ("left_shoulder", "right_shoulder") if n in names]
    if len(shoulders) == 2:  # the robot's torso is rigid: its shoulders turn with the human torso about the pelvis
        from rwsdk.embodiments.humanoid.targets import frame_from_y_z

        def torso(p: NDArray) -> NDArray:  # y: right -> left shoulder, z: pelvis -> mid-shoulders (as body_rotations)
            return frame_from_y_z(
                p[..., shoulders[0], :] - p[..., shoulders[1], :], p[..., shoulders, :].mean(axis=-2) - p[..., 0, :]
            )

        R_home = torso(robot[None])[0]
        R_human = torso(human)
        for k in shoulders:
            out[:, k] = out[:, 0] + R_human @ (R_home.T @ (robot[k] - robot[0]))
    for k in range(1, len(names)):
        if k in hips or k in shoulders:
            continue
        p = names.index(parents[k])  # type: ignore[arg-type]
        if p >= k:
            raise ValidationError("scale_keypoints.parents", f"{names[k]}'s parent listed before it", repr(parents))
        hl = _length(human[:, k], human[:, p])
        s = _length(robot[k], robot[p]) / hl if hl > 1e-6 else 0.0
        out[:, k] = out[:, p] + s * (human[:, k] - human[:, p])
        scales[names[k]] = s
    return out, scales
