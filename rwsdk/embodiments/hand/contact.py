"""Contact-preserving targets: fingertips that touched an object stay on its surface, outside it.

For every object of the demo with a mesh (path or ``trimesh.Trimesh``; ``ObjectTrack.scale`` applied),
a human fingertip closer than ``threshold`` to the surface at a frame is "in contact". Its robot
fingertip then gets an extra position target: the closest surface point, moved out along the face
normal by the fingertip's collision radius (so the sphere touches the surface instead of entering it).
Signed distances use trimesh (positive inside a watertight mesh).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import FileFormatError, MissingDependencyError


@dataclass(frozen=True)
class ContactTargets:
    """mask (T, F) tips in contact; targets (T, F, 3) [m] palm frame (NaN where no contact); object per tip ('' none)."""

    mask: NDArray[np.bool_]
    targets: NDArray[np.float64]
    objects: NDArray[np.str_]


def _mesh(obj: Any) -> Any:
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
    return mesh


def closest_surface(demo: Any, points_demo: NDArray[np.float64], valid: NDArray[np.bool_]):
    """Nearest object surface to each point (T, F, 3) [m] of the demo frame, over every object with a mesh.

    Returns dist (T, F) [m] (inf: no object), closest points and outward face normals (T, F, 3) in the
    demo frame, and the object name per point ('' none).
    """
    import trimesh

    T, F, _ = points_demo.shape
    best = np.full((T, F), np.inf)
    closest = np.full((T, F, 3), np.nan)
    normal = np.full((T, F, 3), np.nan)
    names = np.full((T, F), "", dtype=object)
    for obj in demo.objects:
        if obj.mesh is None:
            continue
        mesh = _mesh(obj)
        ok = valid & np.asarray(obj.valid, bool) & np.isfinite(obj.poses).all(axis=(1, 2))
        idx = np.flatnonzero(ok)
        if not idx.size:
            continue
        P = obj.poses[idx]
        inv = np.linalg.inv(P)
        local = np.einsum("tij,tkj->tki", inv[:, :3, :3], points_demo[idx]) + inv[:, None, :3, 3]
        c, d, tri = trimesh.proximity.closest_point(mesh, local.reshape(-1, 3))
        d, c, nrm = d.reshape(len(idx), F), c.reshape(len(idx), F, 3), mesh.face_normals[tri].reshape(len(idx), F, 3)
        better = d < best[idx]
        rows, cols = np.nonzero(better)
        t = idx[rows]
        best[t, cols] = d[rows, cols]
        closest[t, cols] = np.einsum("tij,tj->ti", P[rows, :3, :3], c[rows, cols]) + P[rows, :3, 3]
        normal[t, cols] = np.einsum("tij,tj->ti", P[rows, :3, :3], nrm[rows, cols])
        names[t, cols] = obj.name
    return best, closest, normal, names.astype(str)


def to_palm(palm_poses: NDArray[np.float64], p: NDArray[np.float64], direction: bool = False) -> NDArray[np.float64]:
    """Points (or directions) (T, F, 3) of the demo frame in the palm frame (palm_poses (T, 4, 4))."""
    inv = np.linalg.inv(palm_poses)
    out = np.einsum("tij,tkj->tki", inv[:, :3, :3], np.nan_to_num(p))
    return out if direction else out + inv[:, None, :3, 3]


def contact_targets(
    demo: Any,
    tips_demo: NDArray[np.float64],
    valid: NDArray[np.bool_],
    palm_poses: NDArray[np.float64],
    radii: NDArray[np.float64],
    threshold: float = 0.01,
) -> ContactTargets:
    """Contact targets for human fingertips ``tips_demo`` (T, F, 3) [m] in the demo frame.

    ``palm_poses`` (T, 4, 4): the robot palm in the demo frame; ``radii`` (F,) [m] fingertip sphere radii.
    """
    dist, closest, normal, names = closest_surface(demo, tips_demo, valid)
    mask = dist < threshold
    surf = closest + normal * radii[None, :, None]
    targets = np.where(mask[..., None], to_palm(palm_poses, surf), np.nan)
    return ContactTargets(mask, targets, np.where(mask, names, ""))


def half_spaces(
    demo: Any,
    points_demo: NDArray[np.float64],
    valid: NDArray[np.bool_],
    palm_poses: NDArray[np.float64],
    radii: NDArray[np.float64],
    near: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """Tangent planes (palm frame) at the surface points nearest ``points_demo`` (T, F, 3), pushed out by ``radii``.

    Returns plane points (T, F, 3), unit normals (T, F, 3) and active (T, F): points within ``near`` [m] or inside.
    """
    dist, closest, normal, _ = closest_surface(demo, points_demo, valid)
    c = to_palm(palm_poses, closest + normal * radii[None, :, None])
    n = to_palm(palm_poses, normal, direction=True)
    return c, n, np.isfinite(dist) & (dist < near)


def penetration_depths(
    demo: Any, robot_tips_demo: NDArray[np.float64], valid: NDArray[np.bool_], radii: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(T, F) [m] how deep each robot fingertip sphere enters the deepest object (0 outside / no mesh)."""
    import trimesh

    T, F, _ = robot_tips_demo.shape
    depth = np.zeros((T, F))
    for obj in demo.objects:
        if obj.mesh is None:
            continue
        mesh = _mesh(obj)
        ok = valid & np.asarray(obj.valid, bool) & np.isfinite(obj.poses).all(axis=(1, 2))
        idx = np.flatnonzero(ok)
        if not idx.size:
            continue
        inv = np.linalg.inv(obj.poses[idx])
        local = np.einsum("tij,tkj->tki", inv[:, :3, :3], robot_tips_demo[idx]) + inv[:, None, :3, 3]
        sd = trimesh.proximity.signed_distance(mesh, local.reshape(-1, 3)).reshape(len(idx), F)  # > 0 inside
        depth[idx] = np.maximum(depth[idx], np.maximum(sd + radii[None, :], 0.0))
    return depth
