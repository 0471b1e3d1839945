"""Signed clearance of hand spheres to a posed object mesh, with the outward direction.

Clearance of a sphere = signed distance of its centre to the mesh surface (positive outside)
minus its radius: negative values are penetration depths [m]. The sign comes from
``trimesh``'s ray-based containment test and the distance from its exact closest-point query
(the two halves of ``trimesh.proximity.signed_distance``, kept apart so the closest points, and so
the direction that increases the clearance, come out of the same query).

Spheres whose centre is farther than ``radius + reach`` from the mesh's bounding box are skipped:
they are outside the mesh (the box contains it), their clearance is reported as the distance to the
box minus the radius (a lower bound, above ``reach``) and their direction as zero.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray


def sphere_clearance(
    mesh: Any,
    T_frame_object: NDArray[np.float64],
    centres: NDArray[np.float64],
    radii: NDArray[np.float64],
    reach: float = 0.02,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Clearance of spheres to one posed mesh.

    Args:
        mesh: a ``trimesh.Trimesh`` in the object frame [m] (watertight for a meaningful sign).
        T_frame_object: (4, 4) pose of the object in the frame of ``centres``.
        centres: (S, 3) [m]; radii: (S,) [m].
        reach: [m] spheres farther than this from the mesh's bounding box are not queried.

    Returns:
        clearance (S,) [m] (negative: penetration) and normals (S, 3): unit directions in the frame of
        ``centres`` along which moving the sphere increases its clearance (zero for skipped spheres).
    """
    R, t = T_frame_object[:3, :3], T_frame_object[:3, 3]
    local = (centres - t) @ R  # R^T (c - t), row-wise
    lo, hi = mesh.bounds
    box_gap = np.linalg.norm(np.maximum(0.0, np.maximum(lo - local, local - hi)), axis=1)
    clearance = box_gap - radii
    normals = np.zeros_like(local)
    near = box_gap <= radii + reach
    if near.any():
        pts = local[near]
        closest, dist, tri = mesh.nearest.on_surface(pts)
        inside = mesh.contains(pts)
        sign = np.where(inside, -1.0, 1.0)
        clearance[near] = sign * dist - radii[near]
        d = (pts - closest) * sign[:, None]
        norm = np.linalg.norm(d, axis=1)
        face_n = mesh.face_normals[tri]
        n = np.where(norm[:, None] > 1e-9, d / np.maximum(norm, 1e-12)[:, None], face_n)
        normals[near] = n @ R.T
    return clearance, normals
