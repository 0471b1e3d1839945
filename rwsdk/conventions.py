"""The SDK's conventions, in one place, and the few helpers that apply them.

- SI units: metres, radians, seconds.
- Right-handed frames, z up in ``world`` and ``canonical`` frames.
- Quaternions are scalar-first ``(w, x, y, z)`` everywhere inside the SDK. Readers convert at the
  boundary (:func:`quat_xyzw_to_wxyz`) and say which order they read.
- Poses are 4x4 homogeneous matrices ``T_a_b`` mapping points in frame b to frame a.
- Hand keypoints: 21 points in MediaPipe / OpenPose order (:data:`HAND_KEYPOINT_NAMES`).

Every function that takes or returns a quaternion says its order in its name (``quat_wxyz_to_matrix``,
``matrix_to_quat_wxyz``); no name here means two orders. Rotation arithmetic is delegated to
:mod:`scipy.spatial.transform` (well kept, vectorised, explicit about scalar order); this module only fixes the
order and wraps shapes. The one pose error of the SDK is :func:`pose_errors` (angle by :func:`rotation_angle`).
Compiled kernels use the twins in :mod:`rwsdk.kinematics.rotation_kernels` (numba; scalar-last quaternions
there, as Pinocchio's configurations store them, and said so in the names).
"""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

QUATERNION_ORDER: Final = "wxyz"
UP_AXIS: Final = np.array([0.0, 0.0, 1.0])
FRAMES: Final = ("camera", "world", "canonical")

HAND_KEYPOINT_NAMES: Final = (
    "wrist",
    "thumb_cmc", "thumb_mcp", "thumb_ip", "thumb_tip",
    "index_mcp", "index_pip", "index_dip", "index_tip",
    "middle_mcp", "middle_pip", "middle_dip", "middle_tip",
    "ring_mcp", "ring_pip", "ring_dip", "ring_tip",
    "pinky_mcp", "pinky_pip", "pinky_dip", "pinky_tip",
)  # fmt: skip
NUM_HAND_KEYPOINTS: Final = 21
WRIST: Final = 0
THUMB_TIP: Final = 4
INDEX_MCP: Final = 5
INDEX_TIP: Final = 8
MIDDLE_MCP: Final = 9
RING_MCP: Final = 13
FINGERTIPS: Final = (4, 8, 12, 16, 20)
HAND_SIDES: Final = ("left", "right")

ROTATION_TOL: Final = 1e-6
"""Max deviation of R^T R from identity and of det(R) from 1 accepted as a proper rotation."""
QUATERNION_NORM_TOL: Final = 1e-6
"""Max deviation of |q| from 1 accepted as a unit quaternion."""


def quat_xyzw_to_wxyz(q: ArrayLike) -> NDArray[np.float64]:
    """Reorder scalar-last quaternions (..., 4) to the SDK's scalar-first order."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., 3:4], q[..., 0:3]], axis=-1)


def quat_wxyz_to_xyzw(q: ArrayLike) -> NDArray[np.float64]:
    """Reorder scalar-first quaternions (..., 4) to scalar-last (for libraries that want it)."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., 1:4], q[..., 0:1]], axis=-1)


def quat_wxyz_to_matrix(q_wxyz: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternions (..., 4) in (w, x, y, z) order -> rotation matrices (..., 3, 3).

    The caller validates the norm first (:func:`rwsdk.core.validation.check_unit_quaternions`);
    this function does not renormalise silently beyond scipy's own float rounding.
    """
    from scipy.spatial.transform import Rotation  # lazy: scipy.spatial costs ~0.3 s to import

    q = np.asarray(q_wxyz, dtype=float)
    flat = q.reshape(-1, 4)
    mats = Rotation.from_quat(flat, scalar_first=True).as_matrix()
    return mats.reshape(q.shape[:-1] + (3, 3))


def matrix_to_quat_wxyz(R: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrices (..., 3, 3) -> unit quaternions (..., 4), (w, x, y, z), w >= 0."""
    from scipy.spatial.transform import Rotation

    R = np.asarray(R, dtype=float)
    flat = R.reshape(-1, 3, 3)
    q = Rotation.from_matrix(flat).as_quat(scalar_first=True, canonical=True)
    return q.reshape(R.shape[:-2] + (4,))


def rot_z(yaw: ArrayLike) -> NDArray[np.float64]:
    """Rotations (..., 3, 3) by ``yaw`` (...,) [rad] about the z axis (the up axis of ``world`` and ``canonical``)."""
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.zeros(np.shape(yaw) + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1], R[..., 2, 2] = c, -s, s, c, 1.0
    return R


def make_pose(R: ArrayLike, t: ArrayLike) -> NDArray[np.float64]:
    """Stack rotations (..., 3, 3) and translations (..., 3) into poses (..., 4, 4)."""
    R = np.asarray(R, dtype=float)
    t = np.asarray(t, dtype=float)
    batch = np.broadcast_shapes(R.shape[:-2], t.shape[:-1])
    T = np.zeros(batch + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = t
    T[..., 3, 3] = 1.0
    return T


def pose_from_quat_wxyz(t: ArrayLike, q_wxyz: ArrayLike) -> NDArray[np.float64]:
    """Translations (..., 3) [m] and (w, x, y, z) quaternions (..., 4) -> poses (..., 4, 4)."""
    return make_pose(quat_wxyz_to_matrix(q_wxyz), t)


def invert_pose(T: ArrayLike) -> NDArray[np.float64]:
    """Exact inverse of rigid poses (..., 4, 4): (R, t) -> (R^T, -R^T t)."""
    T = np.asarray(T, dtype=float)
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    return make_pose(Rt, -np.einsum("...ij,...j->...i", Rt, T[..., :3, 3]))


def transform_points(T: ArrayLike, p: ArrayLike) -> NDArray[np.float64]:
    """Apply rigid poses to points.

    ``T`` (4, 4) applies to points of any shape (..., 3). A batch of poses ``T`` (B..., 4, 4)
    applies per batch element to points (B..., 3) or (B..., N, 3).
    """
    T = np.asarray(T, dtype=float)
    p = np.asarray(p, dtype=float)
    R = T[..., :3, :3]
    t = T[..., :3, 3]
    if T.ndim == 2:
        return p @ R.T + t
    if p.ndim == T.ndim - 1:
        return np.einsum("...ij,...j->...i", R, p) + t
    return np.einsum("...ij,...nj->...ni", R, p) + t[..., None, :]


def normalize(v: ArrayLike, axis: int = -1, eps: float = 1e-12) -> NDArray[np.float64]:
    """Unit vectors along ``axis``; vectors shorter than ``eps`` come back as NaN (never zero)."""
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v, axis=axis, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > eps, v / np.where(n > eps, n, 1.0), np.nan)


def rotation_angle(R: ArrayLike) -> NDArray[np.float64]:
    """Angle [rad] in [0, pi] of rotations (..., 3, 3): atan2(|vee(R - R^T)| / 2, (tr R - 1) / 2).

    Accurate near 0 and near pi (unlike arccos of the trace alone, which loses ~1e-8 rad near 0).
    """
    R = np.asarray(R, dtype=float)
    s = 0.5 * np.linalg.norm(
        np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1), axis=-1
    )
    c = 0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0)
    return np.arctan2(s, c)


def pose_errors(achieved: ArrayLike, targets: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Position error (...,) [m] and geodesic orientation error (...,) [rad] between poses (..., 4, 4).

    The angle is :func:`rotation_angle` of ``R_achieved^T R_target``. Frames whose target holds NaN give NaN.
    """
    achieved = np.asarray(achieved, dtype=float)
    targets = np.asarray(targets, dtype=float)
    pos = np.linalg.norm(achieved[..., :3, 3] - targets[..., :3, 3], axis=-1)
    return pos, rotation_angle(np.swapaxes(achieved[..., :3, :3], -1, -2) @ targets[..., :3, :3])
