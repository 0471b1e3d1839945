"""21 hand keypoints from MANO: the MANO joint order, and keypoints from the 778 posed vertices without the model.

MANO joint order (21): 0 wrist, 1-3 index, 4-6 middle, 7-9 pinky, 10-12 ring, 13-15 thumb (each proximal ->
distal), 16-20 tips thumb, index, middle, ring, pinky. :data:`MEDIAPIPE_FROM_MANO` maps it to the SDK's
MediaPipe order (``kp_mediapipe = kp_mano[:, MEDIAPIPE_FROM_MANO]``).

Vertices -> keypoints (:func:`keypoints_from_mano_verts`), a fixed linear map of the vertices:

- wrist: centroid of the 16 vertices of the mesh's one boundary loop (the open wrist);
- fingertips: the tip vertices thumb 744, index 320, middle 443, ring 554, pinky 671 (on the skin, at the
  finger's end, as MediaPipe places its tips);
- the 15 joints: centroids of :data:`JOINT_RINGS`, the vertices within 4 mm (geodesic, from the fingertip) of the
  joint's level on the finger, the level found once from the motion of a real take (``tools/derive_mano_rings.py``:
  rigid segmentation along the finger, refined to the best pivot). Only the MANO topology (vertex ids, faces) is
  used, never the MANO model or its joint regressor; the bound measured against the take is in
  ``docs/readers/hoi_npz.md``.
"""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import NDArray

NUM_MANO_VERTS: Final = 778
NUM_MANO_JOINTS: Final = 21
MANO_JOINT_NAMES: Final = (
    "wrist",
    "index1", "index2", "index3", "middle1", "middle2", "middle3", "pinky1", "pinky2", "pinky3",
    "ring1", "ring2", "ring3", "thumb1", "thumb2", "thumb3",
    "thumb_tip", "index_tip", "middle_tip", "ring_tip", "pinky_tip",
)  # fmt: skip
MEDIAPIPE_FROM_MANO: Final = (0, 13, 14, 15, 16, 1, 2, 3, 17, 4, 5, 6, 18, 10, 11, 12, 19, 7, 8, 9, 20)
"""For each MediaPipe keypoint (wrist, thumb cmc..tip, index mcp..tip, middle, ring, pinky) its MANO joint index."""
TIP_VERTICES: Final = {"thumb": 744, "index": 320, "middle": 443, "ring": 554, "pinky": 671}

JOINT_RINGS: Final[dict[str, tuple[int, ...]]] = {
    "wrist": (38, 78, 79, 92, 108, 117, 118, 119, 120, 121, 122, 214, 215, 234, 239, 279),
    "thumb1": (4, 13, 14, 26, 27, 63, 64, 65, 94, 113, 128, 236),
    "thumb2": (28, 31, 104, 124, 125, 126, 249, 250, 251, 266, 267, 287),
    "thumb3": (697, 699, 700, 702, 704, 705, 706, 710, 711, 712, 713, 714, 753, 754),
    "index1": (62, 132, 137, 138, 139, 150, 168, 169, 170, 173, 177, 228, 262, 263),
    "index2": (46, 47, 48, 155, 221, 223, 224, 272, 273, 280, 282, 283),
    "index3": (303, 305, 306, 310, 315, 316, 322, 325, 328, 334, 336, 346, 347),
    "middle1": (75, 76, 185, 228, 246, 247, 262, 288, 368, 370, 371, 379, 384),
    "middle2": (356, 357, 372, 390, 400, 404, 405),
    "middle3": (414, 415, 420, 422, 427, 430, 431, 438, 441, 458, 459),
    "ring1": (76, 141, 197, 198, 480, 488, 489, 490, 492, 494, 498, 510, 579),
    "ring2": (468, 469, 513),
    "ring3": (506, 507, 514, 517, 518, 519, 520, 521, 522, 523, 524, 551, 552, 563, 564, 565, 567),
    "pinky1": (71, 74, 77, 100, 101, 147, 148, 160, 202, 289, 291, 484, 485, 488, 493, 772, 774),
    "pinky2": (584, 586, 587, 588, 589, 590, 591, 596, 607, 609, 610, 617),
    "pinky3": (618, 621, 624, 625, 626, 629, 631, 632, 634, 635, 636, 637, 638, 639, 640, 641, 668, 680, 681, 682, 684, 685),
}
"""MANO joint name (``wrist``, ``<finger><1|2|3>`` as in :data:`MANO_JOINT_NAMES`) -> the vertex ids averaged."""


def _regressor() -> NDArray[np.float64]:
    """(21, 778) rows summing to 1: MANO-order keypoints = W @ vertices."""
    W = np.zeros((NUM_MANO_JOINTS, NUM_MANO_VERTS))
    for k, name in enumerate(MANO_JOINT_NAMES):
        if name.endswith("_tip"):
            W[k, TIP_VERTICES[name[:-4]]] = 1.0
        else:
            ids = list(JOINT_RINGS[name])
            W[k, ids] = 1.0 / len(ids)
    return W


VERTEX_REGRESSOR: Final = _regressor()


def keypoints_from_mano_verts(verts: NDArray[np.floating]) -> NDArray[np.float64]:
    """Keypoints (T, 21, 3) [m] in MediaPipe order from posed MANO vertices (T, 778, 3) [m].

    A frame with any non-finite vertex gives NaN keypoints (the caller marks it invalid).
    """
    v = np.asarray(verts, dtype=np.float64)
    kp = np.einsum("jv,tvc->tjc", VERTEX_REGRESSOR, v)
    return kp[:, MEDIAPIPE_FROM_MANO]


def mediapipe_from_mano_joints(joints: NDArray[np.floating]) -> NDArray[np.float64]:
    """MANO-order joints (T, 21, 3) -> MediaPipe-order keypoints (T, 21, 3), float64."""
    return np.asarray(joints, dtype=np.float64)[:, MEDIAPIPE_FROM_MANO]
