"""Derive the MANO vertex rings that :mod:`rwsdk_readers._mano_keypoints` averages into joints.

Run: ``python plugins/rwsdk-readers/tools/derive_mano_rings.py [take.npz]`` (default: the bundled TACO take).
It prints the ring table; ``tests/test_mano_keypoints.py`` re-runs :func:`derive_rings` and checks the shipped
table is what it gives. Only the take's posed vertices and the MANO faces are used (never the MANO model or its
joint regressor). The method, for each finger:

1. geodesic distance ``d`` of every vertex from the fingertip vertex (Dijkstra over mesh edges, edge lengths
   averaged over the take's frames);
2. a 1-D rigid segmentation along ``d``: the three cuts ``0 < a < b < c < E`` (2 mm grid, ``E`` = 100 mm, 130 mm
   for the thumb, which reaches further into the palm) that minimise the summed within-segment scatter
   ``sum_seg sum_{i,j in seg} s_ij**2 / |seg|``, where ``s_ij`` is the standard deviation over time of the distance
   between vertices i and j (0 for two vertices on one rigid bone). The outer cuts ``a`` (DIP; thumb IP) and ``c``
   (MCP; thumb CMC) are kept: those joints bend by 0.8-1.5 rad in the take;
3. the middle joint (PIP; thumb MCP) barely moves in the take (MANO pose range 0.15-0.6 rad, index 0.15), so the
   motion cannot place it: it sits at the fraction ``MIDDLE_FRACTION`` of the way from ``a`` to ``c``, the share of
   the middle phalanx in middle + proximal phalanx length (thumb: proximal phalanx in proximal + metacarpal) of
   typical adult hand bones (an anatomical prior, approximately 3/8; see docs/readers/hoi_npz.md);
4. the ring: vertices with ``|d - level| < 4 mm``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray
from scipy.sparse.csgraph import dijkstra

TIPS = {"thumb": 744, "index": 320, "middle": 443, "ring": 554, "pinky": 671}
STEP_M, BAND_M = 0.002, 0.004
END_M = {"thumb": 0.130, "index": 0.100, "middle": 0.100, "ring": 0.100, "pinky": 0.100}
MIDDLE_FRACTION = {"thumb": 0.40, "index": 0.36, "middle": 0.37, "ring": 0.38, "pinky": 0.36}
DEFAULT_TAKE = Path(__file__).resolve().parents[1] / "tests" / "data" / "hoi_taco" / "taco_20231104_010.npz"


def edges(faces: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Unique undirected edges (E, 2) and the boundary edges (used by one face only)."""
    e = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    u, count = np.unique(e, axis=0, return_counts=True)
    return u, u[count == 1]


def distance_scatter(verts: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, N) std over time [m] of the distance between every two vertices of ``verts`` (T, N, 3)."""
    n = verts.shape[1]
    m1, m2 = np.zeros((n, n)), np.zeros((n, n))
    for v in verts:
        d = np.linalg.norm(v[:, None] - v[None], axis=-1)
        m1 += d
        m2 += d * d
    m1 /= len(verts)
    return np.sqrt(np.maximum(m2 / len(verts) - m1 * m1, 0.0))


def _cuts(d: NDArray[np.float64], s: NDArray[np.float64], end: float) -> list[float]:
    lv = np.arange(0.0, end + 1e-9, STEP_M)
    n = len(lv) - 1
    cost = np.full((n + 1, n + 1), np.inf)
    for i in range(n + 1):
        for j in range(i + 2, n + 1):
            m = (d >= lv[i]) & (d < lv[j])
            if m.sum() >= 3:
                cost[i, j] = (s[np.ix_(m, m)] ** 2).sum() / m.sum()
    best = min(
        (cost[0, a] + cost[a, b] + cost[b, c] + cost[c, n], a, b, c)
        for a in range(2, n)
        for b in range(a + 2, n)
        for c in range(b + 2, n - 1)
    )
    return [float(lv[k]) for k in best[1:]]


def derive_rings(verts: NDArray[np.float64], faces: NDArray[np.int64]) -> dict[str, tuple[int, ...]]:
    """Ring vertex ids per joint (``"wrist"``, ``"<finger><1|2|3>"``, 1 nearest the palm) from a take."""
    verts = np.asarray(verts, float)
    u, boundary = edges(np.asarray(faces))
    length = np.linalg.norm(verts[:, u[:, 0]] - verts[:, u[:, 1]], axis=-1).mean(axis=0)
    n = verts.shape[1]
    graph = sp.coo_matrix((length, (u[:, 0], u[:, 1])), shape=(n, n)).tocsr()
    geo = dijkstra(graph, directed=False, indices=list(TIPS.values()))
    s = distance_scatter(verts)
    rings: dict[str, tuple[int, ...]] = {"wrist": tuple(int(i) for i in np.unique(boundary))}
    for d, finger in zip(geo, TIPS):
        a, _, c = _cuts(d, s, END_M[finger])
        levels = (c, a + MIDDLE_FRACTION[finger] * (c - a), a)  # joints 1 (palm side), 2, 3
        for j, level in enumerate(levels, start=1):
            rings[f"{finger}{j}"] = tuple(int(i) for i in np.flatnonzero(np.abs(d - level) < BAND_M))
    return rings


def main(path: Path = DEFAULT_TAKE) -> None:
    with np.load(path, allow_pickle=False) as z:
        rings = derive_rings(z["right_mano_verts"], z["right_mano_faces"])
    for name, ids in rings.items():
        print(f'    "{name}": {ids},')


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else DEFAULT_TAKE)
