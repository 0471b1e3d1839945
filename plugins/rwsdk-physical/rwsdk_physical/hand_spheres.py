"""Sphere approximation of a hand from its 21 MediaPipe keypoints.

Each bone (a segment between two keypoints) is a capsule of a fixed radius, approximated by spheres
placed along it at most ``spacing`` apart (so neighbouring spheres overlap and the union is within
``r - sqrt(r^2 - (spacing/2)^2)`` of the capsule surface). Radii are half the thickness of an adult
hand at that bone (ANSUR-style averages, rounded to the millimetre):

| bones | radius [mm] |
|---|---|
| palm: wrist-index_mcp, wrist-middle_mcp, wrist-ring_mcp, wrist-pinky_mcp, the four knuckle links | 12 |
| thumb: cmc-mcp / mcp-ip / ip-tip (and wrist-cmc) | 11 / 10 / 9 (11) |
| fingers: mcp-pip / pip-dip / dip-tip | 10 / 9 / 8 |

The palm uses the wrist to every knuckle (not only the MediaPipe drawing connections) so that the
palm is filled, not just outlined.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FINGER_RADII = (0.010, 0.009, 0.008)  # [m] proximal, middle, distal phalanx
THUMB_RADII = (0.011, 0.011, 0.010, 0.009)  # [m] wrist-cmc, cmc-mcp, mcp-ip, ip-tip
PALM_RADIUS = 0.012  # [m]


def _bones() -> tuple[tuple[int, int, float], ...]:
    bones: list[tuple[int, int, float]] = [
        (0, 1, THUMB_RADII[0]),
        (1, 2, THUMB_RADII[1]),
        (2, 3, THUMB_RADII[2]),
        (3, 4, THUMB_RADII[3]),
    ]
    for mcp in (5, 9, 13, 17):
        bones.append((0, mcp, PALM_RADIUS))
        bones += [(mcp + k, mcp + k + 1, FINGER_RADII[k]) for k in range(3)]
    bones += [(5, 9, PALM_RADIUS), (9, 13, PALM_RADIUS), (13, 17, PALM_RADIUS), (1, 5, PALM_RADIUS)]
    return tuple(bones)


BONES: tuple[tuple[int, int, float], ...] = _bones()
"""(parent keypoint, child keypoint, radius [m]) of every capsule of the hand model."""


def hand_spheres(
    keypoints: NDArray[np.float64], present: NDArray[np.bool_] | None = None, spacing: float = 0.006
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Sphere centres and radii of one frame's hand.

    Args:
        keypoints: (21, 3) [m].
        present: (21,) bool; bones touching a missing keypoint are left out. None: all present.
        spacing: [m] the largest distance between neighbouring sphere centres along a bone.

    Returns:
        centres (S, 3) [m] and radii (S,) [m]; S = 0 when no bone has both ends present.
    """
    kp = np.asarray(keypoints, dtype=float)
    ok = np.ones(len(kp), bool) if present is None else np.asarray(present, bool)
    centres, radii = [], []
    for a, b, r in BONES:
        if not (ok[a] and ok[b]):
            continue
        n = max(2, int(np.ceil(np.linalg.norm(kp[b] - kp[a]) / spacing)) + 1)
        s = np.linspace(0.0, 1.0, n)[:, None]
        centres.append(kp[a] + s * (kp[b] - kp[a]))
        radii.append(np.full(n, r))
    if not centres:
        return np.zeros((0, 3)), np.zeros(0)
    return np.concatenate(centres), np.concatenate(radii)
