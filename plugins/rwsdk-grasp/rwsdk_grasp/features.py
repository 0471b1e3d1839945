"""Scale-invariant hand-shape features for the gesture classifier.

Every feature is a ratio of lengths or an angle, so it does not change with hand size, with a
rigid motion of the hand, or with mirroring (a left hand gives the same features as the mirrored
right hand). The palm size ``s`` is the wrist -> middle-finger MCP distance.

Features (:data:`FEATURE_NAMES`, 11 per frame):

- ``tip_<finger>``: fingertip to palm-centre distance / s (palm centre = mean of wrist, index MCP,
  ring MCP, the whole-hand gripper origin), for the 5 fingers;
- ``pinch``: thumb tip to index tip distance / s (the pinch aperture);
- ``curl_<finger>``: sum of the three bending angles between consecutive bones [rad] (0 for a
  straight finger, about 3 for a closed fist), for the 5 fingers.
"""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import INDEX_MCP, INDEX_TIP, MIDDLE_MCP, RING_MCP, THUMB_TIP, WRIST

FINGERS: Final = ("thumb", "index", "middle", "ring", "pinky")
# keypoint chains wrist -> base -> ... -> tip, MediaPipe order
CHAINS: Final = ((0, 1, 2, 3, 4), (0, 5, 6, 7, 8), (0, 9, 10, 11, 12), (0, 13, 14, 15, 16), (0, 17, 18, 19, 20))
FEATURE_NAMES: Final = tuple(f"tip_{f}" for f in FINGERS) + ("pinch",) + tuple(f"curl_{f}" for f in FINGERS)


def palm_size(keypoints: NDArray[np.float64]) -> NDArray[np.float64]:
    """Wrist to middle MCP distance: keypoints (..., 21, 3) [m] -> (...) [m]."""
    return np.linalg.norm(keypoints[..., MIDDLE_MCP, :] - keypoints[..., WRIST, :], axis=-1)


def palm_centre(keypoints: NDArray[np.float64]) -> NDArray[np.float64]:
    """Mean of wrist, index MCP and ring MCP: (..., 21, 3) -> (..., 3) [m]."""
    return keypoints[..., [WRIST, INDEX_MCP, RING_MCP], :].mean(axis=-2)


def pinch_aperture(keypoints: NDArray[np.float64]) -> NDArray[np.float64]:
    """Thumb tip to index tip distance / palm size: (..., 21, 3) -> (...) [1]."""
    gap = np.linalg.norm(keypoints[..., THUMB_TIP, :] - keypoints[..., INDEX_TIP, :], axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return gap / palm_size(keypoints)


def _angle(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angle [rad] between vectors (..., 3), robust near 0 and pi (atan2 of |a x b| and a . b)."""
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.einsum("...i,...i->...", a, b))


def finger_curl(keypoints: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per-finger curl [rad]: (..., 21, 3) -> (..., 5), thumb first."""
    out = []
    for chain in CHAINS:
        bones = [keypoints[..., chain[i + 1], :] - keypoints[..., chain[i], :] for i in range(4)]
        out.append(sum(_angle(bones[i], bones[i + 1]) for i in range(3)))
    return np.stack(out, axis=-1)


def hand_features(keypoints: NDArray[np.float64]) -> NDArray[np.float64]:
    """Feature vectors of hand shapes: keypoints (..., 21, 3) [m] -> (..., 11) (see module doc).

    Degenerate hands (zero palm size) and NaN keypoints give NaN features; callers mark those
    frames invalid.
    """
    kp = np.asarray(keypoints, dtype=float)
    s = palm_size(kp)[..., None]
    tips = kp[..., [c[-1] for c in CHAINS], :]
    with np.errstate(invalid="ignore", divide="ignore"):
        tip = np.linalg.norm(tips - palm_centre(kp)[..., None, :], axis=-1) / s
        return np.concatenate([tip, pinch_aperture(kp)[..., None], finger_curl(kp)], axis=-1)
