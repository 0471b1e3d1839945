"""Per-hand arrays from an MPS hand tracking table: validity, MediaPipe-ordered keypoints, wrist poses.

A hand is tracked on a row when its confidence is > 0 (as in projectaria_tools); other rows keep
NaN keypoints and ``valid`` False whatever numbers (zeros, -1) the file holds there.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import NUM_HAND_KEYPOINTS, pose_from_quat_wxyz, quat_xyzw_to_wxyz
from rwsdk.core.hand import HandTrack
from rwsdk.errors import FileFormatError
from rwsdk_readers import _aria_layout as L
from rwsdk_readers._csv import NumericTable

QUATERNION_NORM_TOL = 1e-3
"""Largest |norm(q) - 1| accepted and renormalised away (the CSV prints about 6 digits)."""


def confidence(table: NumericTable, side: str) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """(N,) confidence in [0, 1] (0 where not tracked) and (N,) valid = confidence > 0."""
    col = L.confidence_column(side)
    table.require_finite([col])
    conf = table.col(col)
    valid = conf > 0
    over = np.flatnonzero(valid & (conf > 1))
    if over.size:
        raise FileFormatError(
            table.path,
            f"line {int(table.lines[over[0]])}, column {col!r}: "
            f"expected a confidence <= 1 (or -1 for not tracked), got {conf[over[0]]!r}",
        )
    return np.where(valid, conf, 0.0), valid


def _wrist_pose(table: NumericTable, side: str, valid: NDArray[np.bool_]) -> tuple[NDArray[np.float64] | None, float]:
    """(N, 4, 4) T_device_wrist (NaN on invalid rows) and the largest |q| - 1 renormalised away."""
    t_cols, q_cols = L.wrist_translation_columns(side), L.wrist_quaternion_columns(side)
    if not any(table.has(c) for c in t_cols + q_cols):
        return None, 0.0
    table.require_finite(t_cols + q_cols, rows=valid)
    q = quat_xyzw_to_wxyz(table.cols(q_cols))
    norm = np.linalg.norm(q, axis=-1)
    dev = np.where(valid, np.abs(norm - 1.0), 0.0)
    bad = np.flatnonzero(dev > QUATERNION_NORM_TOL)
    if bad.size:
        r = int(bad[0])
        raise FileFormatError(
            table.path,
            f"line {int(table.lines[r])}, columns {q_cols}: "
            f"quaternion norm {norm[r]:.6f}, expected 1 within {QUATERNION_NORM_TOL}",
        )
    pose = np.full((len(q), 4, 4), np.nan)
    pose[valid] = pose_from_quat_wxyz(table.cols(t_cols)[valid], q[valid] / norm[valid, None])
    return pose, float(dev.max(initial=0.0))


def results_hand(table: NumericTable, side: str) -> tuple[HandTrack, float]:
    """``hand_tracking_results``: keypoints (N, 21, 3) [m, device frame] in MediaPipe order, wrist_pose
    (N, 4, 4) when the file has T_device_wrist; also the largest quaternion norm error renormalised."""
    conf, valid = confidence(table, side)
    names = [c for i in range(NUM_HAND_KEYPOINTS) for c in L.landmark_columns(side, i)]
    table.require_finite(names, rows=valid)
    aria = table.cols(names).reshape(-1, NUM_HAND_KEYPOINTS, 3)
    kp = np.full(aria.shape, np.nan)
    present = np.ones((len(kp), NUM_HAND_KEYPOINTS), bool)
    for mp_i, aria_i in enumerate(L.ARIA_INDEX_OF_MEDIAPIPE):
        if aria_i is None:
            present[:, mp_i] = False
        else:
            kp[valid, mp_i] = aria[valid, aria_i]
    pose, qdev = _wrist_pose(table, side, valid)
    t = table.col(L.TIMESTAMP_COLUMN) * 1e-6
    return HandTrack(side, t, kp, valid=valid, confidence=conf, keypoint_valid=present, wrist_pose=pose), qdev


def wrist_palm_hand(table: NumericTable, side: str) -> HandTrack:
    """``wrist_and_palm_poses``: keypoint 0 (wrist) [m, device frame] only; keypoint_valid marks just it."""
    conf, valid = confidence(table, side)
    cols = L.wrist_position_columns(side)
    table.require_finite(cols, rows=valid)
    kp = np.full((len(conf), NUM_HAND_KEYPOINTS, 3), np.nan)
    kp[valid, 0] = table.cols(cols)[valid]
    present = np.zeros((len(conf), NUM_HAND_KEYPOINTS), bool)
    present[:, 0] = True
    return HandTrack(side, table.col(L.TIMESTAMP_COLUMN) * 1e-6, kp, valid=valid, confidence=conf, keypoint_valid=present)


def timestamps(table: NumericTable) -> NDArray[np.float64]:
    """(N,) [s] from tracking_timestamp_us, which must be finite and strictly increasing."""
    table.require_finite([L.TIMESTAMP_COLUMN])
    us = table.col(L.TIMESTAMP_COLUMN)
    back = np.flatnonzero(np.diff(us) <= 0)
    if back.size:
        r = int(back[0]) + 1
        raise FileFormatError(
            table.path,
            f"line {int(table.lines[r])}, column {L.TIMESTAMP_COLUMN!r}: "
            f"not strictly increasing ({us[r - 1]:.0f} then {us[r]:.0f})",
        )
    return us * 1e-6
