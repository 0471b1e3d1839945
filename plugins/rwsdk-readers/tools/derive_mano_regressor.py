"""Derive the MANO vertex regressor that :mod:`rwsdk_readers._mano_keypoints` applies to get joints.

Run: ``python plugins/rwsdk-readers/tools/derive_mano_regressor.py [take.npz] [--write]`` (default: the bundled TACO
take). It prints the table as JSON, or with ``--write`` writes it to ``rwsdk_readers/data/mano_keypoints.json``;
``tests/test_mano_keypoints.py`` re-runs :func:`derive_weights` and checks the shipped table is what it gives.
Only the take's posed vertices and the MANO faces are used, never the MANO model or its joint regressor.
A MANO joint is the point about which the bones on either side of it rotate (linear blend
skinning), so each joint is found from the motion, for each finger:

1. ``d``: geodesic distance of every vertex from the fingertip vertex (Dijkstra over the mesh edges, edge lengths
   averaged over the frames); a *band* at level ``l`` is the vertices with ``d`` in ``[l - 12, l - 4]`` mm (distal
   side) or ``[l + 4, l + 12]`` mm (proximal side);
2. joint levels: the relative rotation range between the two bands around ``l`` (each band's rigid motion fitted
   by Kabsch), smoothed over 5 mm, peaks at a joint that moves. The distal joint (DIP; thumb IP) and the proximal
   one (MCP; thumb CMC) are its maxima in anatomical search windows (:data:`WINDOWS_M`); the middle joint (PIP;
   thumb MCP) sits at :data:`MIDDLE_FRACTION` of the way between them (the share of the middle phalanx in middle +
   proximal phalanx length in adult hands, about 3/8): in the take it moves too little to be found;
3. the joint's trajectory: the functional rotation centre of the two bands (the MCPs' and CMC's proximal side is
   the palm: the vertices that move rigidly with the wrist rim), a linear least-squares point fixed in both bands'
   frames, tied to the centroid of the vertex ring at the level (``|d - l| < 4`` mm) by a small ridge term (which
   decides only along a hinge's axis);
4. the regressor row: non-negative weights summing to 1, fitted by NNLS to that trajectory over all frames (as
   MANO's own regressor is a non-negative vertex combination), on the vertices within 20 mm of it (mean distance
   over the frames) or within 12 mm of its level (20 mm for the MCPs and the CMC). A joint whose bands rotate
   less than :data:`MIN_MOTION_RAD` relative to each other, or whose regressed position leaves the hand (the mesh
   closed at the wrist) on a checked frame, a failed estimate, is the ring centroid instead. Wrist: the centroid
   of the rim vertices (the mesh's one boundary loop).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import trimesh
from numpy.typing import NDArray
from scipy.optimize import nnls
from scipy.sparse.csgraph import dijkstra
from scipy.spatial.transform import Rotation

TIPS = {"thumb": 744, "index": 320, "middle": 443, "ring": 554, "pinky": 671}
WINDOWS_M = {
    "thumb": ((0.025, 0.050), (0.070, 0.110)),
    "index": ((0.015, 0.045), (0.055, 0.090)),
    "middle": ((0.015, 0.045), (0.055, 0.090)),
    "ring": ((0.015, 0.045), (0.055, 0.090)),
    "pinky": ((0.015, 0.032), (0.055, 0.080)),
}
"""Search windows [m] of geodesic distance from the tip for the (distal, proximal) joint of each finger."""
MIDDLE_FRACTION = {"thumb": 0.40, "index": 0.36, "middle": 0.37, "ring": 0.38, "pinky": 0.36}
MIN_MOTION_RAD = 0.3
BAND_OUT_M, BAND_IN_M, RING_M, PALM_RIGID_M = 0.012, 0.004, 0.004, 0.0015
RIDGE = 1e-3
NEIGHBOURHOOD_M = 0.020
HULL_EVERY = 5  # frames between the checks that a functional centre lies inside the hand
DEFAULT_TAKE = Path(__file__).resolve().parents[1] / "tests" / "data" / "hoi_taco" / "taco_20231104_010.npz"


def edges(faces: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Unique undirected edges (E, 2) and the boundary edges (used by one face only)."""
    e = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    u, count = np.unique(e, axis=0, return_counts=True)
    return u, u[count == 1]


def closed_mesh(v: NDArray[np.float64], faces: NDArray[np.int64], boundary: NDArray[np.int64]) -> trimesh.Trimesh:
    """The MANO mesh with its wrist hole closed by a fan to the rim's centroid (watertight, outward faces)."""
    loop = set(map(tuple, np.sort(boundary, axis=1)))
    directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    rim = [e for e in directed if tuple(sorted(e)) in loop]
    fan = np.array([[b, a, len(v)] for a, b in rim])
    centre = v[np.unique(boundary)].mean(axis=0)
    return trimesh.Trimesh(np.vstack([v, centre]), np.vstack([faces, fan]), process=False)


def kabsch(verts: NDArray[np.float64], idx: NDArray[np.int64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Rigid motions (T, 3, 3), (T, 3) taking frame 0's ``idx`` vertices to each frame's (least squares)."""
    p0, p = verts[0, idx], verts[:, idx]
    c0, c = p0.mean(axis=0), p.mean(axis=1)
    R = np.stack([Rotation.align_vectors(q - cq, p0 - c0)[0].as_matrix() for q, cq in zip(p, c)])
    return R, c - np.einsum("tij,j->ti", R, c0)


def _relative_range(Rc: NDArray[np.float64], Rp: NDArray[np.float64]) -> float:
    rel = Rotation.from_matrix(np.einsum("tji,tjk->tik", Rp, Rc))
    return float((rel * rel[0].inv()).magnitude().max())


def _ring(d: NDArray[np.float64], level: float) -> NDArray[np.int64]:
    width = RING_M
    while np.count_nonzero(np.abs(d - level) < width) < 4:  # the thumb's mesh is coarse: widen to 4 vertices
        width += 0.001
    return np.flatnonzero(np.abs(d - level) < width)


def _bands(d: NDArray[np.float64], level: float) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    distal = np.flatnonzero((d > level - BAND_OUT_M) & (d < level - BAND_IN_M))
    proximal = np.flatnonzero((d > level + BAND_IN_M) & (d < level + BAND_OUT_M))
    return distal, proximal


def _profile(verts: NDArray[np.float64], d: NDArray[np.float64], levels: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.zeros(len(levels))
    for k, level in enumerate(levels):
        distal, proximal = _bands(d, level)
        if len(distal) >= 4 and len(proximal) >= 4:
            out[k] = _relative_range(kabsch(verts, distal)[0], kabsch(verts, proximal)[0])
    return np.convolve(out, np.ones(5) / 5, mode="same")


def _centre(verts, child, parent, x0) -> tuple[NDArray[np.float64], float]:
    """(T, 3) functional rotation centre of two vertex sets, and their relative rotation range [rad]."""
    Rc, tc = kabsch(verts, child)
    Rp, tp = kabsch(verts, parent)
    A = (Rc - Rp).reshape(-1, 3)
    b = -(tc - tp).reshape(-1)
    lam = RIDGE * len(verts)
    x = np.linalg.solve(A.T @ A + lam * np.eye(3), A.T @ b + lam * x0)
    centre = 0.5 * (np.einsum("tij,j->ti", Rc, x) + tc + np.einsum("tij,j->ti", Rp, x) + tp)
    return centre, _relative_range(Rc, Rp)


def _regress(verts: NDArray[np.float64], target: NDArray[np.float64], cand: NDArray[np.int64]) -> dict[int, float]:
    A = np.transpose(verts[:, cand], (0, 2, 1)).reshape(-1, len(cand))
    big = 10.0  # the sum-to-one row, weighted to hold (units: m)
    w, _ = nnls(np.vstack([A, np.full((1, len(cand)), big)]), np.concatenate([target.reshape(-1), [big]]))
    keep = w > 1e-4
    w = np.round(w[keep] / w[keep].sum(), 4)
    return {int(i): float(x) for i, x in zip(cand[keep], w)}


def _apply(verts: NDArray[np.float64], row: dict[int, float]) -> NDArray[np.float64]:
    w = np.array(list(row.values()))
    return np.einsum("tkc,k->tc", verts[:, list(row)], w / w.sum())


def derive_weights(
    verts: NDArray[np.float64], faces: NDArray[np.int64], report: list[str] | None = None
) -> dict[str, dict[int, float]]:
    """Regressor rows per joint (``"wrist"``, ``"<finger><1|2|3>"``, 1 nearest the palm): vertex id -> weight.

    ``report``, when given, receives one line per joint: level, relative rotation range, and the mean distance
    [mm] between the regressed joint and the functional centre it was fitted to.
    """
    verts = np.asarray(verts, float)
    u, boundary = edges(np.asarray(faces))
    n = verts.shape[1]
    length = np.linalg.norm(verts[:, u[:, 0]] - verts[:, u[:, 1]], axis=-1).mean(axis=0)
    graph = sp.coo_matrix((length, (u[:, 0], u[:, 1])), shape=(n, n)).tocsr()
    geo = dijkstra(graph, directed=False, indices=list(TIPS.values()))
    rim = np.unique(boundary)
    rim_dist = np.linalg.norm(verts[:, :, None] - verts[:, None, rim], axis=-1)  # (T, N, R)
    palm = np.flatnonzero(rim_dist.std(axis=0).max(axis=1) < PALM_RIGID_M)
    hulls = {t: closed_mesh(verts[t], faces, boundary) for t in range(0, len(verts), HULL_EVERY)}
    weights: dict[str, dict[int, float]] = {"wrist": {int(i): round(1.0 / len(rim), 6) for i in rim}}
    levels = np.round(np.arange(0.010, 0.115, 0.001), 3)
    for d, finger in zip(geo, TIPS):
        profile = _profile(verts, d, levels)
        found = []
        for lo, hi in WINDOWS_M[finger]:
            inside = (levels >= lo) & (levels <= hi)
            found.append(float(levels[inside][np.argmax(profile[inside])]))
        distal, proximal = found
        middle = distal + MIDDLE_FRACTION[finger] * (proximal - distal)
        for j, level in ((3, distal), (2, middle), (1, proximal)):
            ring = _ring(d, level)
            child, parent = _bands(d, level)
            if j == 1:
                parent = palm
            centre, moved = _centre(verts, child, parent, verts[0, ring].mean(axis=0))
            near = np.linalg.norm(verts - centre[:, None], axis=-1).mean(axis=0)
            cand = np.flatnonzero((near < NEIGHBOURHOOD_M) | (np.abs(d - level) < (0.020 if j == 1 else 0.012)))
            row = _regress(verts, centre, cand)
            joint = _apply(verts, row)
            inside = all(m.contains(joint[t][None])[0] for t, m in hulls.items())
            functional = moved >= MIN_MOTION_RAD and inside
            if not functional:
                centre = verts[:, ring].mean(axis=1)
                row = {int(i): round(1.0 / len(ring), 4) for i in ring}
            weights[f"{finger}{j}"] = row
            if report is not None:
                fit = np.linalg.norm(_apply(verts, row) - centre, axis=-1).mean()
                why = "too little motion" if moved < MIN_MOTION_RAD else "its regressed joint leaves the hand"
                how = "functional centre" if functional else f"ring centroid ({why})"
                report.append(
                    f"{finger}{j}: level {level * 1000:.0f} mm from the tip, bands rotate {moved:.2f} rad, {how}, "
                    f"regressor {fit * 1000:.2f} mm from it, {len(row)} vertices"
                )
    return weights


def derive_palm_sides(verts: NDArray[np.float64], faces: NDArray[np.int64]) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Palm vertices (rigid with the wrist rim) on the palmar and on the dorsal side: those whose outward normal
    (face winding), averaged over the frames, points along (> 0.6) / against (< -0.6) the side the fingertips curl
    to, away from the wrist -> middle-MCP axis. Topology, so valid for any MANO mesh, left or right."""
    from rwsdk_readers._mano_keypoints import keypoints_from_mano_verts

    verts = np.asarray(verts, float)
    _, boundary = edges(np.asarray(faces))
    rim = np.unique(boundary)
    rim_dist = np.linalg.norm(verts[:, :, None] - verts[:, None, rim], axis=-1)
    palm = np.flatnonzero(rim_dist.std(axis=0).max(axis=1) < PALM_RIGID_M)
    kp = keypoints_from_mano_verts(verts)
    axis = kp[:, 9] - kp[:, 0]
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    tips = kp[:, [8, 12, 16, 20]].mean(axis=1) - kp[:, 0]
    curl = tips - np.sum(tips * axis, axis=1, keepdims=True) * axis
    curl /= np.linalg.norm(curl, axis=1, keepdims=True)
    normals = np.stack([trimesh.Trimesh(v, faces, process=False).vertex_normals[palm] for v in verts])
    side = np.einsum("tkc,tc->k", normals, curl) / len(verts)
    return tuple(int(i) for i in palm[side > 0.6]), tuple(int(i) for i in palm[side < -0.6])


def table(path: Path = DEFAULT_TAKE, report: list[str] | None = None) -> dict:
    """The JSON document of ``rwsdk_readers/data/mano_keypoints.json`` derived from the take at ``path``."""
    with np.load(path, allow_pickle=False) as z:
        verts, faces = z["right_mano_verts"], z["right_mano_faces"]
    weights = derive_weights(verts, faces, report)
    palmar, dorsal = derive_palm_sides(verts, faces)
    return {
        "about": "MANO vertex -> joint regressor of rwsdk_readers._mano_keypoints, written by tools/derive_mano_regressor.py "
        "from the bundled TACO take (posed vertices and MANO topology only; no MANO model). Do not edit by hand.",
        "joint_weights": {name: {str(k): v for k, v in row.items()} for name, row in weights.items()},
        "palmar_vertices": list(palmar),
        "dorsal_vertices": list(dorsal),
    }


def main(argv: list[str]) -> None:
    """``[take.npz] [--write]``: print the table as JSON, or write it into the package (``--write``)."""
    args = [a for a in argv if a != "--write"]
    report: list[str] = []
    doc = table(Path(args[0]) if args else DEFAULT_TAKE, report)
    if "--write" in argv:
        out = Path(__file__).resolve().parents[1] / "rwsdk_readers" / "data" / "mano_keypoints.json"
        with out.open("w", encoding="utf-8") as fh:
            json.dump(doc, fh, indent=1)
            fh.write("\n")
        print(f"wrote {out}")
    else:
        json.dump(doc, sys.stdout, indent=1)
    print("\n".join(report), file=sys.stderr)


if __name__ == "__main__":
    main(sys.argv[1:])
