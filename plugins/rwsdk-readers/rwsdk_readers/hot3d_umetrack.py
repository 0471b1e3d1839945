"""UmeTrack hand skeleton (HOT3D ``umetrack_hand_user_profile.json``) and its forward kinematics.

The skeleton, learnt from the UmeTrack model description in facebookresearch/hand_tracking_toolkit
and facebookresearch/hot3d (read, not copied):

- 22 joints, each a hinge with a rotation axis and a rest position (pivot) in the wrist frame [mm].
  Joints ``4f .. 4f+3`` are the four hinges of digit ``f`` (0 thumb, 1 index, 2 middle, 3 ring,
  4 pinky), chained from the wrist; joints 20 and 21 are the wrist's own two hinges, already part of
  the recorded wrist transform, so (as in the reference) they are not applied.
- A hinge moves its child points by ``p -> R(axis * angle) (p - pivot) + pivot``.
- 17 bone frames: 0 root and 1 wrist (both the wrist transform), then per digit three frames
  ``2+3f+i`` = wrist transform times the digit's first ``i+2`` hinges (proximal, intermediate,
  distal segment).
- 21 landmarks, each linearly skinned to up to 3 bone frames from its rest position: 5 fingertips,
  the wrist, 3 joints per digit (thumb: intermediate and distal frame origins, other digits:
  proximal, intermediate and distal frame origins), the palm centre.
- The profile is a LEFT hand. A right hand uses the same skeleton mirrored through the wrist frame's
  x = 0 plane (the wrist transform's x column negated before skinning).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from rwsdk.errors import FileFormatError

MM_TO_M: Final = 1e-3
NUM_DIGITS: Final = 5
NUM_FINGER_JOINTS: Final = 4 * NUM_DIGITS  # the 20 hinges the kinematics applies
NUM_FRAMES: Final = 2 + 3 * NUM_DIGITS
NUM_LANDMARKS: Final = 21

# Bone frame each UmeTrack landmark is bound to (palm centre, index 20, blends several and is not
# checked); a profile with another binding is another skeleton layout and is refused.
EXPECTED_LANDMARK_BONES: Final = (4, 7, 10, 13, 16, 1, 2, 3, 1, 5, 6, 1, 8, 9, 1, 11, 12, 1, 14, 15)

# MediaPipe index -> UmeTrack landmark index (HOT3D LANDMARK order: 0-4 fingertips thumb..pinky,
# 5 wrist, 6-7 thumb intermediate/distal, 8-19 index..pinky proximal/intermediate/distal, 20 palm).
# THUMB_CMC is not a UmeTrack landmark: it is the origin of the thumb's proximal frame (the pivot of
# thumb hinge 1), the thumb's counterpart of the MCP landmarks of the other digits.
THUMB_CMC_FROM_PIVOT: Final = -1
MEDIAPIPE_FROM_UMETRACK: Final = (
    5,                     # 0 wrist            <- WRIST_JOINT
    THUMB_CMC_FROM_PIVOT,  # 1 thumb_cmc        <- pivot of thumb hinge 1 (proximal frame origin)
    6, 7, 0,               # 2-4 thumb mcp, ip, tip   <- THUMB_INTERMEDIATE, THUMB_DISTAL, THUMB_FINGERTIP
    8, 9, 10, 1,           # 5-8 index mcp, pip, dip, tip
    11, 12, 13, 2,         # 9-12 middle
    14, 15, 16, 3,         # 13-16 ring
    17, 18, 19, 4,         # 17-20 pinky
)  # fmt: skip


@dataclass(frozen=True, eq=False)
class UmeTrackSkeleton:
    """The hand model of one HOT3D user profile, in metres (left hand).

    Attributes:
        axes: (22, 3) hinge rotation axes, wrist frame.
        pivots: (22, 3) [m] hinge rest positions, wrist frame.
        limits: (22, 2) [rad] joint limits as given (informational, not enforced).
        landmark_rest: (21, 3) [m] landmark rest positions, wrist frame.
        landmark_bones: (21, K) int bone frame indices.
        landmark_weights: (21, K) skinning weights.
        hand_scale: the profile's ``hand_scale`` (the reference kinematics does not apply it).
    """

    axes: NDArray[np.float64]
    pivots: NDArray[np.float64]
    limits: NDArray[np.float64]
    landmark_rest: NDArray[np.float64]
    landmark_bones: NDArray[np.int64]
    landmark_weights: NDArray[np.float64]
    hand_scale: float

    @property
    def num_joints(self) -> int:
        return len(self.axes)


def _array(path: Path, model: dict, key: str, shape: tuple[int | None, ...]) -> NDArray[np.float64]:
    if key not in model:
        raise FileFormatError(path, f"hand_model has no {key!r}")
    try:
        arr = np.asarray(model[key], dtype=float)
    except (TypeError, ValueError):
        raise FileFormatError(path, f"hand_model.{key} is not a numeric array") from None
    if arr.ndim != len(shape) or any(d is not None and d != s for d, s in zip(shape, arr.shape)):
        raise FileFormatError(path, f"hand_model.{key} has shape {arr.shape}, expected {shape}")
    if not np.isfinite(arr).all():
        raise FileFormatError(path, f"hand_model.{key} holds NaN or inf")
    return arr


def parse_skeleton(path: Path, doc: object) -> UmeTrackSkeleton:
    """Validate a parsed ``umetrack_hand_user_profile.json`` and convert it to metres."""
    if not isinstance(doc, dict) or not isinstance(doc.get("hand_model"), dict):
        raise FileFormatError(path, "expected a JSON object with a 'hand_model' object")
    model = doc["hand_model"]
    axes = _array(path, model, "joint_rotation_axes", (None, 3))
    n = len(axes)
    if n < NUM_FINGER_JOINTS:
        raise FileFormatError(path, f"hand_model has {n} joints, expected at least {NUM_FINGER_JOINTS}")
    pivots = _array(path, model, "joint_rest_positions", (n, 3)) * MM_TO_M
    limits = _array(path, model, "joint_limits", (n, 2)) if "joint_limits" in model else np.full((n, 2), np.nan)
    rest = _array(path, model, "landmark_rest_positions", (NUM_LANDMARKS, 3)) * MM_TO_M
    bones = _array(path, model, "landmark_rest_bone_indices", (NUM_LANDMARKS, None))
    weights = _array(path, model, "landmark_rest_bone_weights", bones.shape)
    parent = _array(path, model, "joint_parent", (n,))
    frame_index = _array(path, model, "joint_frame_index", (n,))
    if np.abs(np.linalg.norm(axes, axis=1) - 1.0).max() > 1e-4:
        raise FileFormatError(path, "hand_model.joint_rotation_axes are not unit vectors")
    for f in range(NUM_DIGITS):
        j = 4 * f
        want_parent = [255, j, j + 1, j + 2]
        want_frames = [2 + 3 * f, 3 + 3 * f, 4 + 3 * f]
        if list(parent[j : j + 4]) != want_parent or list(frame_index[j + 1 : j + 4]) != want_frames:
            raise FileFormatError(
                path, f"digit {f}: joint_parent / joint_frame_index do not follow the UmeTrack 5 x 4 hinge layout"
            )
    if bones.min() < 0 or bones.max() >= NUM_FRAMES:
        raise FileFormatError(path, f"landmark_rest_bone_indices outside 0..{NUM_FRAMES - 1}")
    if tuple(int(b) for b in bones[:20, 0]) != EXPECTED_LANDMARK_BONES or not np.allclose(weights[:20, 0], 1.0):
        raise FileFormatError(
            path, "landmark bone binding differs from the UmeTrack landmark order (fingertips, wrist, digit joints, palm)"
        )
    return UmeTrackSkeleton(axes, pivots, limits, rest, bones.astype(np.int64), weights, float(model.get("hand_scale", 1.0)))


def _hinge_transforms(skeleton: UmeTrackSkeleton, angles: NDArray[np.float64]) -> NDArray[np.float64]:
    """(T, 20) [rad] -> (T, 20, 4, 4) rotation of each hinge about its pivot, wrist frame."""
    T = len(angles)
    rotvec = skeleton.axes[None, :NUM_FINGER_JOINTS] * angles[:, :NUM_FINGER_JOINTS, None]
    R = Rotation.from_rotvec(rotvec.reshape(-1, 3)).as_matrix().reshape(T, NUM_FINGER_JOINTS, 3, 3)
    pivot = skeleton.pivots[:NUM_FINGER_JOINTS]
    L = np.zeros((T, NUM_FINGER_JOINTS, 4, 4))
    L[..., :3, :3] = R
    L[..., :3, 3] = pivot - np.einsum("tjab,jb->tja", R, pivot)
    L[..., 3, 3] = 1.0
    return L


def bone_frames(skeleton: UmeTrackSkeleton, angles: NDArray[np.float64], wrist: NDArray[np.float64]) -> NDArray[np.float64]:
    """The 17 bone frames (T, 17, 4, 4): rest-pose wrist-frame points -> world, for skinning.

    ``wrist``: (T, 4, 4) skinning wrist transforms (already mirrored for a right hand).
    """
    L = _hinge_transforms(skeleton, angles)
    frames = np.empty((len(angles), NUM_FRAMES, 4, 4))
    frames[:, 0] = wrist
    frames[:, 1] = wrist
    for f in range(NUM_DIGITS):
        M = wrist
        for k in range(4):
            M = M @ L[:, 4 * f + k]
            if k >= 1:
                frames[:, 2 + 3 * f + k - 1] = M
    return frames


def mediapipe_keypoints(
    skeleton: UmeTrackSkeleton, angles: NDArray[np.float64], wrist_pose: NDArray[np.float64], right: bool
) -> NDArray[np.float64]:
    """21 keypoints (T, 21, 3) [m] in MediaPipe order from UmeTrack poses.

    ``angles``: (T, >=20) [rad] joint angles (only the 20 digit hinges are applied);
    ``wrist_pose``: (T, 4, 4) recorded wrist transforms (proper rotations); ``right``: mirror the
    left-hand profile into a right hand.
    """
    wrist = np.array(wrist_pose, dtype=float)
    if right:
        wrist[:, :, 0] *= -1.0
    frames = bone_frames(skeleton, np.asarray(angles, dtype=float), wrist)
    rest_h = np.concatenate([skeleton.landmark_rest, np.ones((NUM_LANDMARKS, 1))], axis=1)
    # landmark l = sum_k w_lk * frames[b_lk] @ rest_l
    sel = frames[:, skeleton.landmark_bones]  # (T, 21, K, 4, 4)
    pts = np.einsum("tlkab,lb,lk->tla", sel, rest_h, skeleton.landmark_weights)[..., :3]
    thumb_cmc = np.einsum("tab,b->ta", frames[:, 2], np.append(skeleton.pivots[1], 1.0))[:, :3]
    order = np.array(MEDIAPIPE_FROM_UMETRACK)
    out = pts[:, np.where(order < 0, 0, order)]
    out[:, order < 0] = thumb_cmc[:, None]
    return out
