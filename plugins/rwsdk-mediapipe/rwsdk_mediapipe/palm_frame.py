"""A wrist pose from the 21 keypoints: origin at the wrist, axes from the palm.

Convention (the same for both sides, so a left hand's frame is the mirror image of the
construction, not of the anatomy):

- x: unit vector wrist -> middle-finger MCP (along the palm, towards the fingers);
- z: unit normal of the palm plane, ``(index MCP - wrist) x (pinky MCP - wrist)``, made orthogonal
  to x (for a right hand it points out of the palm's front, for a left hand out of its back);
- y = z x x.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import INDEX_MCP, MIDDLE_MCP, WRIST, make_pose, normalize

PINKY_MCP = 17


def palm_rotations(keypoints: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotations (T, 3, 3) of the palm frame from keypoints (T, 21, 3); NaN rows stay NaN."""
    kp = np.asarray(keypoints, dtype=float)
    x = normalize(kp[:, MIDDLE_MCP] - kp[:, WRIST])
    n = np.cross(kp[:, INDEX_MCP] - kp[:, WRIST], kp[:, PINKY_MCP] - kp[:, WRIST])
    z = normalize(n - np.sum(n * x, axis=1, keepdims=True) * x)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=-1)


def wrist_poses(keypoints: NDArray[np.float64], valid: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Wrist poses (T, 4, 4) in the keypoints' frame; NaN on frames that are not ``valid``."""
    T = make_pose(palm_rotations(keypoints), np.asarray(keypoints, dtype=float)[:, WRIST])
    T[~np.asarray(valid, bool)] = np.nan
    return T
