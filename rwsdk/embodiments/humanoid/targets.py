"""Per-frame IK targets from canonical human keypoints: scaled points, base/torso rotations, foot contacts.

All in the canonical frame A (z up, floor at z = 0 after scaling). A contact phase locks its foot at
one pose for the whole phase: flat, yaw = the phase's mean heel->toe heading, position = the mean
scaled ankle over the phase, height so that the sole lies on the floor. That lock is what makes the
robot's foot not slide.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.humanoid.contacts import contact_runs
from rwsdk.embodiments.humanoid.spec import FootSpec


@dataclass(frozen=True)
class SequenceTargets:
    """Targets of a whole sequence (T frames, K body points).

    Attributes:
        points: (T, K, 3) [m]; base_rot, torso_rot: (T, 3, 3); contact: (2, T) bool (left, right);
        foot_poses: (2, T, 4, 4) locked foot-frame poses (NaN where not in contact); floor: [m] floor height.
    """

    points: NDArray[np.float64]
    base_rot: NDArray[np.float64]
    torso_rot: NDArray[np.float64]
    contact: NDArray[np.bool_]
    foot_poses: NDArray[np.float64]
    floor: float = 0.0


def _unit(v: NDArray) -> NDArray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-9)


def frame_from_y_z(y: NDArray[np.float64], z: NDArray[np.float64]) -> NDArray[np.float64]:
    """(T, 3, 3) rotations with y along ``y`` (T, 3) and z as close to ``z`` (T, 3) as orthogonality allows."""
    y = _unit(y)
    z = _unit(z - np.sum(z * y, axis=-1, keepdims=True) * y)
    x = np.cross(y, z)
    return np.stack([x, y, z], axis=-1)


def body_rotations(points: NDArray[np.float64], names: tuple[str, ...]) -> tuple[NDArray, NDArray]:
    """Base rotation (y = right->left hip, z = up) and torso rotation (y = right->left shoulder, z =
    pelvis->shoulders), each (T, 3, 3), from keypoints (T, K, 3)."""
    g = {n: points[:, names.index(n)] for n in ("pelvis", "left_hip", "right_hip", "left_shoulder", "right_shoulder")}
    up = np.broadcast_to([0.0, 0.0, 1.0], g["pelvis"].shape)
    base = frame_from_y_z(g["left_hip"] - g["right_hip"], up)
    mid = 0.5 * (g["left_shoulder"] + g["right_shoulder"])
    torso = frame_from_y_z(g["left_shoulder"] - g["right_shoulder"], mid - g["pelvis"])
    return base, torso


def foot_locks(
    ankle: NDArray[np.float64],
    toe: NDArray[np.float64],
    contact: NDArray[np.bool_],
    foot: FootSpec,
    ankle_offset: NDArray,
    floor: float = 0.0,
) -> NDArray[np.float64]:
    """(T, 4, 4) locked foot-frame poses (NaN outside contact) of one foot.

    Args:
        ankle, toe: (T, 3) [m] scaled targets; contact: (T,); foot: the spec's foot;
        ankle_offset: (3,) [m] the ankle body point in the foot frame (its xy is put over the mean ankle);
        floor: [m] floor height.
    """
    out = np.full((len(contact), 4, 4), np.nan)
    for a, b in contact_runs(contact):
        d = (toe[a:b] - ankle[a:b])[:, :2].mean(axis=0)
        yaw = float(np.arctan2(d[1], d[0]))
        c, s = np.cos(yaw), np.sin(yaw)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        T = np.eye(4)
        T[:3, :3] = R
        T[:2, 3] = ankle[a:b, :2].mean(axis=0) - (R @ ankle_offset)[:2]
        T[2, 3] = floor - float(foot.corners[:, 2].mean())
        out[a:b] = T
    return out
