"""HOT3D hands: UmeTrack pose stream + user profile -> per-side HandTrack fields on a timeline."""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Final

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import pose_from_quat_wxyz
from rwsdk.errors import FileFormatError
from rwsdk_readers.hot3d_files import HandStream, as_arrays, read_json, read_umetrack_jsonl
from rwsdk_readers.hot3d_umetrack import NUM_FINGER_JOINTS, UmeTrackSkeleton, mediapipe_keypoints, parse_skeleton

HANDS_FILE: Final = "umetrack_hand_pose_trajectory.jsonl"
PROFILE_FILE: Final = "umetrack_hand_user_profile.json"
HAND_SIDE: Final = {"0": "left", "1": "right"}  # HOT3D Handedness: 0 left, 1 right


def read_hands(path: Path) -> tuple[UmeTrackSkeleton, HandStream, NDArray[np.int64]]:
    """Skeleton, parsed hand stream and its (strictly increasing) timestamps [ns]."""
    skeleton = parse_skeleton(path / PROFILE_FILE, read_json(path / PROFILE_FILE))
    stream = read_umetrack_jsonl(path / HANDS_FILE, skeleton.num_joints)
    ns = np.asarray(stream.timestamps_ns, dtype=np.int64)
    bad = np.flatnonzero(np.diff(ns) <= 0)
    if len(bad):
        i = int(bad[0])
        raise FileFormatError(
            path / HANDS_FILE,
            f"lines {stream.lines[i]} and {stream.lines[i + 1]}: timestamps not strictly increasing "
            f"({ns[i]} then {ns[i + 1]} ns)",
        )
    if skeleton.hand_scale != 1.0:
        warnings.warn(
            f"{path / PROFILE_FILE}: hand_scale {skeleton.hand_scale} not applied (UmeTrack kinematics ignores it)",
            UserWarning,
            stacklevel=3,
        )
    return skeleton, stream, ns


def hand_tracks(
    skeleton: UmeTrackSkeleton,
    stream: HandStream,
    hand_ns: NDArray[np.int64],
    timeline: NDArray[np.int64],
    R: NDArray[np.float64],
) -> tuple[dict[str, dict], list[str]]:
    """side -> HandTrack fields on ``timeline`` (T frames, ns), in the SDK's z-up world, and conversion notes.

    Fields: ``keypoints`` (T, 21, 3) [m] MediaPipe order, ``wrist_pose`` (T, 4, 4), ``confidence`` (T,),
    ``valid`` (T,); NaN / 0 / False where the hand has no sample. ``R``: (3, 3) HOT3D world -> z-up world.
    """
    rows = np.searchsorted(timeline, hand_ns)
    out, notes = {}, []
    for hid, samples in stream.hands.items():
        side = HAND_SIDE[hid]
        if not samples.rows:
            notes.append(f"hand {hid} ({side}): no samples, no track")
            continue
        t, q = as_arrays(samples)
        W = pose_from_quat_wxyz(t, q)
        kp_h = mediapipe_keypoints(skeleton, np.asarray(samples.angles), W, right=side == "right")
        at = rows[samples.rows]
        n = len(timeline)
        f = {
            "keypoints": np.full((n, 21, 3), np.nan),
            "wrist_pose": np.full((n, 4, 4), np.nan),
            "confidence": np.zeros(n),
            "valid": np.zeros(n, bool),
        }
        f["keypoints"][at] = kp_h if np.array_equal(R, np.eye(3)) else kp_h @ R.T
        W[:, :3, :] = W[:, :3, :] if np.array_equal(R, np.eye(3)) else R @ W[:, :3, :]
        f["wrist_pose"][at] = W
        f["confidence"][at] = samples.confidence
        f["valid"][at] = np.asarray(samples.confidence) > 0.0
        out[side] = f
    wrist = np.abs(np.asarray([a[NUM_FINGER_JOINTS:] for s in stream.hands.values() for a in s.angles]))
    notes += [
        "hands: UmeTrack wrist_xform + joint angles -> 21 MediaPipe keypoints by forward kinematics on "
        "umetrack_hand_user_profile.json "
        "(mm -> m); hand id '0' -> left, '1' -> right (the left-hand profile mirrored through the wrist frame's x = 0 plane)",
        "hands: MediaPipe thumb_cmc = origin of the UmeTrack thumb proximal frame (pivot of thumb hinge 1); "
        "palm-centre landmark not kept",
        f"hands: joint_angles[{NUM_FINGER_JOINTS}:] (wrist hinges, part of wrist_xform) not applied, "
        f"max |value| {wrist.max(initial=0.0):.3g} rad",
        "hands: wrist_pose = wrist_xform (UmeTrack wrist frame, not mirrored); confidence = hand_confidence; "
        "valid where a pose is given with confidence > 0",
    ]
    return out, notes
