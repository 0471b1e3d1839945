"""Collision geometry for finger links that the model file gives visual meshes only.

Some model files model the fingers without collision elements (example-robot-data's ``so100.urdf``:
links ``gripper_link`` and ``jaw`` have visuals only), so in simulation the jaws would close through the
object. An arm's spec lists such links in ``[gripper].collision_from_visual``; for each, every visual mesh
geom of the link (a mesh geom with contype = conaffinity = 0) gets collision copies: its mesh split by
V-HACD (``trimesh ... convex_decomposition``, package ``vhacdx``, extra ``decompose``) into convex pieces,
placed at the visual geom's pose. The convex hull of a whole jaw mesh would fill the gap between the jaws,
which is why the pieces are used and never the hull.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import numpy as np

from rwsdk.errors import FileFormatError, MissingDependencyError, ValidationError

VHACD_RESOLUTION = 100_000  # voxels; V-HACD's default 400 000 takes ~3x longer on the SO-100 jaws (64 pieces each)


@functools.lru_cache(maxsize=32)
def convex_pieces(path: str, scale: tuple[float, float, float]) -> tuple[np.ndarray, ...]:
    """Convex pieces (each (V_i, 3) [m], mesh frame) of the mesh file ``path`` scaled by ``scale``.

    Raises:
        FileFormatError: the file cannot be read as a mesh.
        MissingDependencyError: ``vhacdx`` is not installed.
    """
    import trimesh

    try:
        import vhacdx  # noqa: F401
    except ImportError:
        raise MissingDependencyError("vhacdx", "decompose", "rwsdk-mujoco") from None
    try:
        mesh = trimesh.load(path, force="mesh")
    except Exception as exc:  # trimesh raises many kinds for a bad file
        raise FileFormatError(path, f"cannot read the finger mesh: {exc}") from None
    mesh.apply_scale(np.asarray(scale, float))
    if mesh.is_convex:
        return (np.asarray(mesh.vertices, float),)
    parts = mesh.convex_decomposition(resolution=VHACD_RESOLUTION)
    parts = parts if isinstance(parts, list) else [parts]
    return tuple(np.asarray(p["vertices"] if isinstance(p, dict) else p.vertices, float) for p in parts)


def add_visual_collision(spec: Any, links: tuple[str, ...]) -> int:
    """Give the visual meshes of bodies ``links`` of ``spec`` (MjSpec) convex collision copies; the count added.

    Raises:
        ValidationError: a listed link is not a body of the model or has no visual mesh.
    """
    import mujoco

    added = 0
    for link in links:
        body = spec.body(link)
        if body is None:
            raise ValidationError("[gripper].collision_from_visual", "bodies of the model", repr(link))
        visuals = [g for g in body.geoms if g.type == mujoco.mjtGeom.mjGEOM_MESH and not (g.contype or g.conaffinity)]
        if not visuals:
            raise ValidationError(f"[gripper].collision_from_visual {link!r}", "a link with visual meshes", "none")
        for i, geom in enumerate(visuals):
            mesh = spec.mesh(geom.meshname)
            file = Path(mesh.file)
            if not file.is_absolute():
                file = Path(spec.modelfiledir or ".") / spec.meshdir / file
            for j, verts in enumerate(convex_pieces(str(file), tuple(float(s) for s in mesh.scale))):
                name = f"{link}_visual{i}_piece{j}"
                spec.add_mesh(name=name, uservert=verts.ravel().tolist())
                body.add_geom(
                    name=name, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=name, pos=geom.pos, quat=geom.quat,
                    contype=1, conaffinity=0, group=3, rgba=[0.0, 0.0, 0.0, 0.0], mass=0.0,
                )  # fmt: skip
                added += 1
    return added
