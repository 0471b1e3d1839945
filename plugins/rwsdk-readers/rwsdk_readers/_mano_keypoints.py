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

import json
from importlib import resources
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

TABLE: Final = "data/mano_keypoints.json"
"""The derived table, beside this module (written by ``tools/derive_mano_regressor.py``, a serializer)."""


def _table() -> dict:
    with resources.files("rwsdk_readers").joinpath(TABLE).open(encoding="utf-8") as fh:
        return json.load(fh)


_DATA: Final = _table()
JOINT_WEIGHTS: Final[dict[str, dict[int, float]]] = {
    name: {int(k): float(w) for k, w in row.items()} for name, row in _DATA["joint_weights"].items()
}
"""MANO joint name (``wrist``, ``<finger><1|2|3>`` as in :data:`MANO_JOINT_NAMES`) -> {vertex id: weight}."""
PALMAR_VERTICES: Final = tuple(int(i) for i in _DATA["palmar_vertices"])
DORSAL_VERTICES: Final = tuple(int(i) for i in _DATA["dorsal_vertices"])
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
