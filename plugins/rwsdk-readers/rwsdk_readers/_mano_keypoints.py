"""21 hand keypoints from MANO: the MANO joint order, and keypoints from the 778 posed vertices without the model.

MANO joint order (21): 0 wrist, 1-3 index, 4-6 middle, 7-9 pinky, 10-12 ring, 13-15 thumb (each proximal ->
distal), 16-20 tips thumb, index, middle, ring, pinky. :data:`MEDIAPIPE_FROM_MANO` maps it to the SDK's
MediaPipe order (``kp_mediapipe = kp_mano[:, MEDIAPIPE_FROM_MANO]``).

Vertices -> keypoints (:func:`keypoints_from_mano_verts`), a fixed linear map of the vertices (a (21, 778)
non-negative regressor whose rows sum to 1, so keypoints move rigidly with the mesh):

- wrist: centroid of the 16 vertices of the mesh's one boundary loop (the open wrist);
- fingertips: the tip vertices thumb 744, index 320, middle 443, ring 554, pinky 671 (on the skin, at the
  finger's end, as MediaPipe places its tips);
- the 15 joints: :data:`JOINT_WEIGHTS`, each a few vertices around the joint whose weighted mean follows the
  joint's functional rotation centre over a real take (``tools/derive_mano_regressor.py``: bones fitted as rigid
  bands of vertices, the centre being the point fixed in the bands on both sides of the joint), or, for joints that
  move too little in the take (index PIP, thumb MCP) or whose centre estimate failed (middle and ring MCP, pinky
  PIP), the centroid of the vertex ring around the joint. Only the MANO
  topology (vertex ids, faces) and a take's posed vertices are used, never the MANO model or its joint regressor;
  the bound measured on the take is in ``docs/readers/hoi_npz.md``.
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

JOINT_WEIGHTS: Final[dict[str, dict[int, float]]] = {
    "wrist": {
        38: 0.0625,
        78: 0.0625,
        79: 0.0625,
        92: 0.0625,
        108: 0.0625,
        117: 0.0625,
        118: 0.0625,
        119: 0.0625,
        120: 0.0625,
        121: 0.0625,
        122: 0.0625,
        214: 0.0625,
        215: 0.0625,
        234: 0.0625,
        239: 0.0625,
        279: 0.0625,
    },
    "thumb3": {
        702: 0.1432,
        704: 0.0581,
        706: 0.0466,
        707: 0.0196,
        709: 0.1923,
        711: 0.241,
        715: 0.0316,
        742: 0.2008,
        755: 0.0667,
    },
    "thumb2": {125: 0.25, 267: 0.25, 701: 0.25, 703: 0.25},
    "thumb1": {40: 0.2222, 230: 0.3133, 265: 0.4646},
    "index3": {272: 0.1023, 294: 0.5409, 297: 0.1868, 341: 0.0859, 342: 0.0841},
    "index2": {
        48: 0.0909,
        49: 0.0909,
        57: 0.0909,
        155: 0.0909,
        156: 0.0909,
        165: 0.0909,
        166: 0.0909,
        167: 0.0909,
        194: 0.0909,
        222: 0.0909,
        223: 0.0909,
    },
    "index1": {62: 0.081, 132: 0.0463, 144: 0.1181, 150: 0.2022, 260: 0.1981, 274: 0.3543},
    "middle3": {342: 0.0166, 400: 0.0657, 401: 0.1458, 406: 0.5909, 409: 0.086, 454: 0.0849, 519: 0.0102},
    "middle2": {238: 0.0083, 281: 0.0051, 362: 0.3406, 364: 0.2029, 386: 0.1042, 390: 0.329, 454: 0.0099},
    "middle1": {
        262: 0.1111,
        368: 0.1111,
        370: 0.1111,
        371: 0.1111,
        378: 0.1111,
        379: 0.1111,
        380: 0.1111,
        382: 0.1111,
        388: 0.1111,
    },
    "ring3": {415: 0.0219, 506: 0.0477, 517: 0.1383, 518: 0.326, 523: 0.2809, 541: 0.0125, 563: 0.1728},
    "ring2": {456: 0.0397, 473: 0.3271, 482: 0.1279, 497: 0.0707, 501: 0.1548, 515: 0.2798},
    "ring1": {
        76: 0.0769,
        141: 0.0769,
        197: 0.0769,
        198: 0.0769,
        480: 0.0769,
        488: 0.0769,
        489: 0.0769,
        490: 0.0769,
        492: 0.0769,
        494: 0.0769,
        498: 0.0769,
        510: 0.0769,
        579: 0.0769,
    },
    "pinky3": {503: 0.0498, 585: 0.3322, 601: 0.1655, 615: 0.051, 623: 0.1214, 629: 0.2527, 684: 0.0275},
    "pinky2": {501: 0.0385, 585: 0.1355, 587: 0.2994, 589: 0.1732, 596: 0.0053, 597: 0.1341, 616: 0.214},
    "pinky1": {83: 0.359, 101: 0.0153, 103: 0.0441, 141: 0.0018, 161: 0.2319, 163: 0.1398, 493: 0.0164, 606: 0.1917},
}
"""MANO joint name (``wrist``, ``<finger><1|2|3>`` as in :data:`MANO_JOINT_NAMES`) -> {vertex id: weight}."""


PALMAR_VERTICES: Final = (
    0,
    3,
    24,
    25,
    26,
    27,
    32,
    33,
    34,
    35,
    36,
    37,
    44,
    45,
    53,
    60,
    61,
    63,
    64,
    65,
    66,
    67,
    68,
    69,
    70,
    71,
    72,
    73,
    74,
    77,
    79,
    93,
    94,
    95,
    96,
    97,
    98,
    99,
    101,
    102,
    103,
    106,
    107,
    108,
    109,
    110,
    111,
    112,
    116,
    117,
    118,
    119,
    120,
    130,
    131,
    142,
    146,
    147,
    148,
    149,
    151,
    152,
    154,
    157,
    159,
    188,
    241,
    242,
    243,
    244,
    254,
    255,
    257,
    264,
    268,
    271,
    275,
    278,
    284,
    285,
    769,
    771,
    772,
    773,
    774,
    775,
    776,
    777,
)
DORSAL_VERTICES: Final = (
    14,
    15,
    16,
    17,
    18,
    19,
    20,
    21,
    22,
    23,
    143,
    145,
    158,
    178,
    179,
    180,
    181,
    184,
    186,
    190,
    191,
    192,
    193,
    204,
    205,
    207,
    208,
    209,
    210,
    211,
    214,
    215,
    216,
    217,
    218,
    219,
    227,
    229,
    230,
    234,
    235,
    239,
    259,
    260,
    261,
    270,
    274,
    279,
)
"""Palm vertices on the palmar / dorsal side (outward normal along / against the side the fingers curl to)."""


def _regressor() -> NDArray[np.float64]:
    """(21, 778) rows summing to 1: MANO-order keypoints = W @ vertices."""
    W = np.zeros((NUM_MANO_JOINTS, NUM_MANO_VERTS))
    for k, name in enumerate(MANO_JOINT_NAMES):
        if name.endswith("_tip"):
            W[k, TIP_VERTICES[name[:-4]]] = 1.0
        else:
            row = JOINT_WEIGHTS[name]
            W[k, list(row)] = list(row.values())
            W[k] /= W[k].sum()
    return W


VERTEX_REGRESSOR: Final = _regressor()


def keypoints_from_mano_verts(verts: NDArray[np.floating]) -> NDArray[np.float64]:
    """Keypoints (T, 21, 3) [m] in MediaPipe order from posed MANO vertices (T, 778, 3) [m].

    A frame with any non-finite vertex gives NaN keypoints (the caller marks it invalid).
    """
    v = np.asarray(verts, dtype=np.float64)
    kp = np.einsum("jv,tvc->tjc", VERTEX_REGRESSOR, v)
    return kp[:, MEDIAPIPE_FROM_MANO]


def palm_normals(verts: NDArray[np.floating]) -> NDArray[np.float64]:
    """(T, 3) unit vectors from the dorsal to the palmar side of the palm, from posed MANO vertices (T, 778, 3).

    Topology only (vertex ids), so it needs no faces: the mean palmar minus the mean dorsal vertex.
    """
    v = np.asarray(verts, dtype=np.float64)
    n = v[:, list(PALMAR_VERTICES)].mean(axis=1) - v[:, list(DORSAL_VERTICES)].mean(axis=1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def mediapipe_from_mano_joints(joints: NDArray[np.floating]) -> NDArray[np.float64]:
    """MANO-order joints (T, 21, 3) -> MediaPipe-order keypoints (T, 21, 3), float64."""
    return np.asarray(joints, dtype=np.float64)[:, MEDIAPIPE_FROM_MANO]
