"""Closest points and signed distances to an object mesh, fast enough to run every solver pass.

``trimesh.proximity.closest_point`` is exact but measured 300-350 us per query point on the 2000-face TACO
roller (this machine): 135 frames x 5 tips x 7 queries of a contact-aware retarget would cost ~10 ms a frame.
A precomputed SDF grid would need the same exact query at every grid node (~330k nodes at 2 mm over the roller's
box: ~100 s to build) and is only as exact as its spacing. So :class:`Surface` keeps the exact answer and makes
the search cheap: a KD-tree (scipy) over surface samples (every face centroid plus area-weighted samples,
``spacing`` apart) gives each query point its ``candidates`` nearest samples; the faces they lie on are the
candidate triangles, and ``trimesh.triangles.closest_point`` projects onto each exactly; the nearest wins. The
result equals trimesh's own closest point whenever the true nearest face is among the candidates
(``tests``: within 1e-6 m on the roller for points up to 3 cm away). The sign is the side of the chosen face
(its outward normal): correct for meshes that are not watertight (the roller has 8 broken faces, where
``signed_distance``'s inside test is unreliable), as long as the winding is consistent.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import FileFormatError, MissingDependencyError


def object_mesh(obj: Any) -> Any:
    """The object's mesh as a ``trimesh.Trimesh`` in its own frame, ``scale`` applied.

    Raises:
        MissingDependencyError: trimesh is not installed.
        FileFormatError: the mesh file cannot be read.
    """
    try:
        import trimesh
    except ImportError as exc:
        raise MissingDependencyError(module="trimesh", extra="mesh") from exc
    mesh = obj.mesh
    if not isinstance(mesh, trimesh.Trimesh):
        try:
            mesh = trimesh.load(str(mesh), force="mesh")
        except Exception as exc:  # trimesh raises many types for unreadable files
            raise FileFormatError(mesh, f"object {obj.name!r}: mesh cannot be read ({exc})") from None
    if obj.scale != 1.0:
        mesh = mesh.copy()
        mesh.apply_scale(obj.scale)
    if len(mesh.faces) == 0:
        raise FileFormatError(obj.mesh, f"object {obj.name!r}: the mesh has no faces")
    return mesh


@dataclass(frozen=True, eq=False)
class Surface:
    """One mesh's surface (its own frame) prepared for :meth:`query`."""

    mesh: Any
    tree: Any
    sample_face: NDArray[np.int64]
    candidates: int

    @classmethod
    def of(cls, mesh: Any, spacing: float = 0.002, candidates: int = 8, seed: int = 0) -> Surface:
        """Samples ``spacing`` [m] apart (at most 200k) plus every face centroid, in a KD-tree."""
        import trimesh
        from scipy.spatial import cKDTree

        count = int(min(200_000, max(0.0, mesh.area) / spacing**2))
        pts, face = trimesh.sample.sample_surface(mesh, count, seed=seed) if count else (np.zeros((0, 3)), np.zeros(0, int))
        pts = np.concatenate([mesh.triangles_center, pts])
        face = np.concatenate([np.arange(len(mesh.faces)), np.asarray(face, dtype=np.int64)])
        return cls(mesh, cKDTree(pts), face, int(min(candidates, len(pts))))

    def query(self, points: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """For points (N, 3) [m] (mesh frame): signed distance (N,) [m] (> 0 outside), closest points (N, 3) and the
        outward unit normals (N, 3) of the faces they lie on."""
        import trimesh

        p = np.asarray(points, dtype=float).reshape(-1, 3)
        if not len(p):
            return np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3))
        _, idx = self.tree.query(p, k=self.candidates)
        idx = np.asarray(idx).reshape(len(p), -1)
        faces = self.sample_face[idx]  # (N, k) candidate faces (repeats are harmless)
        tri = self.mesh.triangles[faces.ravel()]
        rep = np.repeat(p, faces.shape[1], axis=0)
        c = trimesh.triangles.closest_point(tri, rep).reshape(len(p), -1, 3)
        d = np.linalg.norm(c - p[:, None], axis=-1)
        best = np.argmin(d, axis=1)
        rows = np.arange(len(p))
        closest, dist, face = c[rows, best], d[rows, best], faces[rows, best]
        normal = self.mesh.face_normals[face]
        side = np.einsum("ij,ij->i", p - closest, normal)
        return np.where(side < 0.0, -dist, dist), closest, normal
