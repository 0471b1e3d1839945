"""Measure the vertex -> keypoint map of :mod:`rwsdk_readers._mano_keypoints` on a take (the numbers quoted in
``docs/readers/hoi_npz.md``). Run: ``python plugins/rwsdk-readers/tools/measure_mano_keypoints.py [take.npz]``.

Printed, per bone / joint:

- bone length mean and std over the frames [mm] (a rigid bone's length is constant; the std bounds how much a
  keypoint slides relative to its bone);
- depth below the skin [mm]: distance to the surface of the mesh closed at the wrist, and whether every joint
  lies inside it on every frame;
- pivot offset [mm]: the distance of each joint keypoint (frame 0) from the functional rotation centre of its two
  neighbouring segments (least squares over the frames on the segments' rigid motions, Kabsch-fitted to the vertices
  between the joints; along a near-hinge's axis, where motion says nothing, the centre is tied to the keypoint by
  a small ridge term, so the offset is the distance from the rotation axis there). The MANO joint is that rotation
  centre up to blend-skinning and pose-corrective deformation; joints that barely move in the take give no
  estimate (``-``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import trimesh
from derive_mano_rings import DEFAULT_TAKE, TIPS, edges
from numpy.typing import NDArray
from rwsdk_readers._mano_keypoints import JOINT_RINGS, MEDIAPIPE_FROM_MANO, keypoints_from_mano_verts
from scipy.sparse.csgraph import dijkstra
from scipy.spatial.transform import Rotation

from rwsdk.conventions import HAND_KEYPOINT_NAMES

CHAINS = {
    "thumb": (1, 2, 3, 4),
    "index": (5, 6, 7, 8),
    "middle": (9, 10, 11, 12),
    "ring": (13, 14, 15, 16),
    "pinky": (17, 18, 19, 20),
}
MIN_MOTION_RAD = 0.3


def kabsch(verts: NDArray[np.float64], idx: NDArray[np.int64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Rigid motions (T, 3, 3), (T, 3) taking frame 0's ``idx`` vertices to each frame's (least squares)."""
    p0, p = verts[0, idx], verts[:, idx]
    c0, c = p0.mean(axis=0), p.mean(axis=1)
    rot, _ = zip(*(Rotation.align_vectors(q - cq, p0 - c0) for q, cq in zip(p, c)))
    R = np.stack([r.as_matrix() for r in rot])
    return R, c - np.einsum("tij,j->ti", R, c0)


def pivot_offset(verts, child, parent, x0) -> float | None:
    Rc, tc = kabsch(verts, child)
    Rp, tp = kabsch(verts, parent)
    A = (Rc - Rp).reshape(-1, 3)
    b = -(tc - tp).reshape(-1)
    motion = Rotation.from_matrix(np.einsum("tji,tjk->tik", Rp, Rc)).magnitude()
    if np.ptp(motion) < MIN_MOTION_RAD:
        return None
    lam = 1e-3 * len(verts)
    x = np.linalg.solve(A.T @ A + lam * np.eye(3), A.T @ b + lam * x0)
    return float(np.linalg.norm(x - x0))


def closed_mesh(v: NDArray[np.float64], faces: NDArray[np.int64], boundary: NDArray[np.int64]) -> trimesh.Trimesh:
    loop = set(map(tuple, np.sort(boundary, axis=1)))
    directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    rim = [e for e in directed if tuple(sorted(e)) in loop]
    fan = np.array([[b, a, len(v)] for a, b in rim])
    centre = v[np.unique(boundary)].mean(axis=0)
    return trimesh.Trimesh(np.vstack([v, centre]), np.vstack([faces, fan]), process=False)


def main(path: Path = DEFAULT_TAKE) -> None:
    with np.load(path, allow_pickle=False) as z:
        verts, faces = z["right_mano_verts"].astype(np.float64), z["right_mano_faces"].astype(np.int64)
    kp = keypoints_from_mano_verts(verts)
    names = HAND_KEYPOINT_NAMES
    print(f"{path.name}: {len(verts)} frames")
    for chain in CHAINS.values():
        for a, b in zip((0, *chain), chain):
            length = np.linalg.norm(kp[:, a] - kp[:, b], axis=-1) * 1000
            print(f"  bone {names[a]:>10} - {names[b]:<10} {length.mean():6.1f} mm  std {length.std():4.2f} mm")
    u, boundary = edges(faces)
    depth, inside = [], True
    joints = [k for k in range(1, 21) if k not in (4, 8, 12, 16, 20)]
    for v, p in zip(verts, kp):
        mesh = closed_mesh(v, faces, boundary)
        inside &= bool(mesh.contains(p[joints]).all())
        depth.append(trimesh.proximity.closest_point(mesh, p[joints])[1])
    depth = np.array(depth) * 1000
    print(f"  every joint inside the closed mesh on every frame: {inside}")
    length = np.linalg.norm(verts[:, u[:, 0]] - verts[:, u[:, 1]], axis=-1).mean(axis=0)
    graph = sp.coo_matrix((length, (u[:, 0], u[:, 1])), shape=(verts.shape[1],) * 2).tocsr()
    geo = dict(zip(TIPS, dijkstra(graph, directed=False, indices=list(TIPS.values()))))
    mano_name = dict(enumerate(MEDIAPIPE_FROM_MANO))
    for finger, chain in CHAINS.items():
        g = geo[finger]
        levels = [float(np.mean(g[list(JOINT_RINGS[f"{finger}{j}"])])) for j in (3, 2, 1)]  # distal -> proximal
        bounds = [0.0, *levels, levels[-1] + 0.02]
        for j, k in enumerate(reversed(chain[:3])):  # DIP (joint 3), PIP, MCP
            child = np.flatnonzero((g > bounds[j] + 0.004) & (g < bounds[j + 1] - 0.004))
            parent = np.flatnonzero((g > bounds[j + 1] + 0.004) & (g < bounds[j + 2] - 0.004))
            off = pivot_offset(verts, child, parent, kp[0, k]) if len(child) >= 4 and len(parent) >= 4 else None
            d = depth[:, joints.index(k)]
            print(
                f"  joint {names[k]:>10}: depth min {d.min():4.1f} median {np.median(d):4.1f} mm, pivot offset "
                + ("-" if off is None else f"{off * 1000:4.1f} mm")
                + f" (MANO joint {mano_name[k]})"
            )


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else DEFAULT_TAKE)
