"""The two RoboWheel hand -> gripper frame constructions, in one gripper convention.

Gripper convention (the one :class:`rwsdk.GraspAction` documents): +z is the approach axis,
pointing from the gripper into the grasp (out of the palm / along the pointing finger), +y is the
closing direction, +x = y x z. Both constructions below produce right-handed frames in it.

Whole-hand (palm involved), keypoints w = wrist, i = index MCP, r = ring MCP::

    o = (w + i + r) / 3,   x = n(r - w),   z = s * n((i - w) x (r - w)),   y = z x x,
    position = o + d_z * z

with ``s = +1`` for a right hand and ``-1`` for a left hand, so z is the palm normal on the palm
side for both (the data check: for the real right hand of rwsdk's sample, (i - w) x (r - w) points
to the palm side; the mirror image flips a cross product).

Finger-only (pinch / precision), t = thumb tip, j = index tip, m = index MCP, c = thumb MCP::

    o = (t + j) / 2,   z = n(j - m),   y = s' * n((j - m) x (m - c)),   x = y x z

z needs no sign choice (it runs from the knuckle to the fingertip). The sign ``s'`` of y is chosen
per frame so that y agrees with the whole-hand y of the same frame (``y_f . y_w >= 0``). On the
621 real right-hand shapes (and their mirror images as left hands) the raw formula already gives
s' = +1 in 619 frames: the two y axes are 5.5 deg apart at best, 26 deg typically and at most 19
deg on the shapes labelled finger-only; only two closed-fist frames (276, 277) exceed 90 deg.
So both constructions name the same hand direction y and a switch of construction is a rotation
of about the angle between the two approach axes (palm normal vs index direction, 5-87 deg,
median 56), never a 180 deg flip about z.

Orthonormality: with exact arithmetic both triads are orthonormal (z is a cross product of a
vector with x, or y of a vector with z). In floating point they are off by ~1e-16; every frame is
still projected on SO(3) with the polar decomposition (SVD, R = U V^T, det fixed to +1) so the
output passes :func:`rwsdk.core.validation.check_rotations` exactly, and any blended frame too.
Degenerate frames (collinear keypoints, zero-length vectors) come out NaN: they stay invalid.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import INDEX_MCP, INDEX_TIP, RING_MCP, THUMB_TIP, WRIST, make_pose, normalize

THUMB_MCP = 2


def orthonormalize(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """Nearest rotation (Frobenius norm) of each (..., 3, 3) matrix; NaN matrices stay NaN."""
    R = np.asarray(R, dtype=float)
    finite = np.isfinite(R).all(axis=(-2, -1))
    out = np.full(R.shape, np.nan)
    if finite.any():
        U, _, Vt = np.linalg.svd(R[finite])
        d = np.sign(np.linalg.det(U @ Vt))
        U[..., :, 2] *= d[..., None]
        out[finite] = U @ Vt
    return out


def _handedness(side: str) -> float:
    return 1.0 if side == "right" else -1.0


def whole_hand_axes(keypoints: NDArray[np.float64], side: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Palm frame: keypoints (T, 21, 3) [m] -> (R (T, 3, 3) columns x, y, z; origin o (T, 3) [m])."""
    w, i, r = keypoints[:, WRIST], keypoints[:, INDEX_MCP], keypoints[:, RING_MCP]
    x = normalize(r - w)
    z = _handedness(side) * normalize(np.cross(i - w, r - w))
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=-1), (w + i + r) / 3.0


def finger_only_axes(
    keypoints: NDArray[np.float64], y_reference: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Pinch frame: keypoints (T, 21, 3) [m], y_reference (T, 3) (the whole-hand y) -> (R, origin)."""
    t, j, m, c = keypoints[:, THUMB_TIP], keypoints[:, INDEX_TIP], keypoints[:, INDEX_MCP], keypoints[:, THUMB_MCP]
    z = normalize(j - m)
    y = normalize(np.cross(j - m, m - c))
    flip = np.einsum("ti,ti->t", y, y_reference) < 0
    y = np.where(flip[:, None], -y, y)
    x = np.cross(y, z)
    return np.stack([x, y, z], axis=-1), 0.5 * (t + j)


def construction_poses(
    keypoints: NDArray[np.float64], side: str, d_z: float, z_sign: float = 1.0
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Both gripper poses per frame: (whole-hand (T, 4, 4), finger-only (T, 4, 4)), NaN if degenerate.

    ``z_sign = -1`` turns the whole-hand frame half a turn about x (z and y flip), used when the
    object says the palm normal points away from it; the finger-only y follows the flipped y.
    """
    Rw, ow = whole_hand_axes(keypoints, side)
    Rw = Rw * np.array([1.0, z_sign, z_sign])
    Rf, of = finger_only_axes(keypoints, Rw[..., 1])
    Rw, Rf = orthonormalize(Rw), orthonormalize(Rf)
    return make_pose(Rw, ow + d_z * Rw[..., 2]), make_pose(Rf, of)


def blend_poses(A: NDArray[np.float64], B: NDArray[np.float64], w: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per-frame interpolation from poses A to B (T, 4, 4) by weights w (T,) in [0, 1]: positions
    linearly, rotations along the geodesic (R = R_A exp(w log(R_A^T R_B))). Where one side is NaN
    and its weight is 0 the other side is returned unchanged."""
    from scipy.spatial.transform import Rotation

    w = np.asarray(w, dtype=float)
    out = np.where((w <= 0.0)[:, None, None], A, B)
    mid = (w > 0.0) & (w < 1.0) & np.isfinite(A).all(axis=(1, 2)) & np.isfinite(B).all(axis=(1, 2))
    if mid.any():
        RA, RB = A[mid, :3, :3], B[mid, :3, :3]
        rel = Rotation.from_matrix(np.swapaxes(RA, 1, 2) @ RB).as_rotvec()
        R = RA @ Rotation.from_rotvec(w[mid, None] * rel).as_matrix()
        p = (1.0 - w[mid, None]) * A[mid, :3, 3] + w[mid, None] * B[mid, :3, 3]
        out[mid] = make_pose(orthonormalize(R), p)
    one_missing = (w > 0.0) & (w < 1.0) & ~mid
    out[one_missing] = np.where(np.isfinite(A[one_missing]).all(axis=(1, 2))[:, None, None], A[one_missing], B[one_missing])
    return out


def smooth_poses(P: NDArray[np.float64], valid: NDArray[np.bool_], window: int) -> NDArray[np.float64]:
    """Centred moving average of poses (T, 4, 4) over ``window`` frames (odd; 1: unchanged).

    Positions are averaged, rotations by the chordal mean (average the matrices, project on SO(3));
    only valid frames contribute and invalid frames stay as they are (NaN).
    """
    if window <= 1:
        return P
    half = window // 2
    X = np.where(valid[:, None, None], P, 0.0)
    c = np.concatenate([np.zeros((1, 4, 4)), np.cumsum(X, axis=0)])
    n = np.concatenate([[0], np.cumsum(valid)])
    idx = np.arange(len(P))
    lo, hi = np.clip(idx - half, 0, len(P)), np.clip(idx + half + 1, 0, len(P))
    count = (n[hi] - n[lo]).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = (c[hi] - c[lo]) / count[:, None, None]
    out = make_pose(orthonormalize(mean[:, :3, :3]), mean[:, :3, 3])
    return np.where(valid[:, None, None], out, P)
