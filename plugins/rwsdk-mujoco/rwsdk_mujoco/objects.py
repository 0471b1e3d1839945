"""Collision geometry of a demo object: its mesh as convex pieces, with mass and friction defaults.

A convex mesh becomes one MuJoCo mesh geom (MuJoCo collides meshes through their convex hull). A
non-convex mesh is split with V-HACD (``trimesh.decomposition.convex_decomposition``, backed by the
``vhacdx`` package) into convex pieces, each its own geom; without ``vhacdx`` a non-convex mesh raises
:class:`rwsdk.errors.MissingDependencyError` instead of being replaced silently by its hull.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rwsdk.errors import FileFormatError, MissingDependencyError, ValidationError

DEFAULT_DENSITY = 500.0  # [kg/m^3] wood / cardboard-like; 5 x 5 x 8 cm box -> 0.1 kg
DEFAULT_FRICTION = (1.0, 0.02, 0.0001)  # sliding [-], torsional [m], rolling [m]; condim 6 (soft finger pads)
# Object contacts as stiff as the composed fingers' (rwsdk_mujoco.gripper_mjcf): with MuJoCo's default solref 0.02 s
# (mixed with the fingers' 0.004 s) an 80 N grip sank the pads 3-4.5 mm into the TACO roller's 3.6 mm handle wall
# and the roller slid in the jaws (iiwa7: 33 slip frames, 2 with these; docs/simulation.md, "Real captures").
OBJECT_SOLREF = (0.004, 1.0)  # [s], damping ratio
OBJECT_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)  # impedance 0.95 -> 0.99 over 1 mm of penetration


@dataclass(frozen=True)
class ObjectGeometry:
    """Convex pieces of one object in its own frame.

    Attributes:
        name: object name (the MuJoCo body name is ``obj_<name>``).
        pieces: list of (V_i, 3) [m] vertex arrays, each convex.
        bottom: [m] lowest z of the mesh in the object frame.
        half_extent: [m] half of the largest bounding-box edge.
    """

    name: str
    pieces: tuple[np.ndarray, ...]
    bottom: float
    half_extent: float


def _load_mesh(obj: Any) -> Any:
    import trimesh

    mesh = obj.mesh
    if mesh is None:
        raise ValidationError(f"ObjectTrack({obj.name}).mesh", "a mesh (trimesh or file) to simulate the object", "None")
    if isinstance(mesh, (str, Path)):
        try:
            mesh = trimesh.load(str(mesh), force="mesh")
        except Exception as exc:  # trimesh raises many kinds for a bad file
            raise FileFormatError(mesh, f"cannot read the object mesh: {exc}") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.vertices) < 4:
        raise ValidationError(f"ObjectTrack({obj.name}).mesh", "a trimesh.Trimesh with >= 4 vertices", type(mesh).__name__)
    mesh = mesh.copy()
    if obj.scale != 1.0:
        mesh.apply_scale(obj.scale)
    return mesh


def object_geometry(obj: Any) -> ObjectGeometry:
    """Convex pieces of ``obj`` (an :class:`rwsdk.ObjectTrack`) in its own frame.

    The convexity test and the decomposition are cached by the scaled mesh's vertex and face bytes (a replay
    asks for the same object's geometry twice, and V-HACD takes seconds).

    Raises:
        ValidationError: the object has no usable mesh.
        MissingDependencyError: the mesh is not convex and ``vhacdx`` is not installed.
    """
    mesh = _load_mesh(obj)
    verts = np.ascontiguousarray(mesh.vertices, dtype=np.float64)
    faces = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    return _geometry(obj.name, verts.tobytes(), faces.tobytes())


@functools.lru_cache(maxsize=16)  # keys hold the mesh bytes: 16 objects of 100k vertices are ~110 MB
def _geometry(name: str, vertices: bytes, faces: bytes) -> ObjectGeometry:
    """:func:`object_geometry` of the mesh with float64 ``vertices`` (V, 3) [m] and int64 ``faces`` (F, 3) as bytes."""
    import trimesh

    mesh = trimesh.Trimesh(np.frombuffer(vertices).reshape(-1, 3), np.frombuffer(faces, np.int64).reshape(-1, 3), process=False)
    if mesh.is_convex:
        pieces: tuple[np.ndarray, ...] = (np.array(mesh.vertices, float),)
    else:
        try:
            import vhacdx  # noqa: F401
        except ImportError:
            raise MissingDependencyError("vhacdx", "decompose", "rwsdk-mujoco") from None
        parts = mesh.convex_decomposition()
        parts = parts if isinstance(parts, list) else [parts]
        pieces = tuple(np.array(p["vertices"] if isinstance(p, dict) else p.vertices, float) for p in parts)
    # V-HACD can return flat pieces (a keyboard's key caps): MuJoCo cannot take the hull of coplanar points and a
    # flat piece encloses no volume, so it is dropped; a mesh with nothing but flat pieces cannot be simulated
    solid = tuple(p for p in pieces if _is_solid(p))
    if not solid:
        raise ValidationError(
            f"ObjectTrack({name}).mesh", "a mesh enclosing a volume (MuJoCo collides convex solids)", "a flat mesh"
        )
    pieces = solid
    for piece in pieces:
        piece.flags.writeable = False  # shared by every caller of the cache
    lo, hi = mesh.bounds
    return ObjectGeometry(name, pieces, float(lo[2]), float(0.5 * (hi - lo).max()))


def _is_solid(points: np.ndarray, rel: float = 1e-4) -> bool:
    """Whether the points (V, 3) span three dimensions: >= 4 points whose smallest principal extent is at least
    ``rel`` of the largest (coplanar or collinear pieces fail)."""
    if len(points) < 4:
        return False
    sv = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
    return bool(sv[-1] > rel * sv[0])


def rest_height(geom: ObjectGeometry, pose: np.ndarray) -> float:
    """[m] z of the lowest convex-piece vertex of ``geom`` at ``pose`` (4, 4): the support the object rests on."""
    return float(min((v @ pose[:3, :3].T + pose[:3, 3])[:, 2].min() for v in geom.pieces))


def add_object(spec: Any, geom: ObjectGeometry, pose: np.ndarray, density: float = DEFAULT_DENSITY, free: bool = True) -> Any:
    """Add ``geom`` as a body at ``pose`` (4, 4) to ``spec``; returns the body. ``free``: with a free joint (it
    moves under physics); else fixed in the world where it is (an obstacle that does not rest on the table)."""
    import mujoco

    from rwsdk.conventions import matrix_to_quat_wxyz

    body = spec.worldbody.add_body(name=f"obj_{geom.name}", pos=pose[:3, 3], quat=matrix_to_quat_wxyz(pose[:3, :3]))
    if free:
        body.add_freejoint(name=f"obj_{geom.name}_free")
    for i, verts in enumerate(geom.pieces):
        mesh_name = f"obj_{geom.name}_piece{i}"
        spec.add_mesh(name=mesh_name, uservert=verts.ravel().tolist())
        body.add_geom(
            name=mesh_name, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh_name, density=density,
            friction=DEFAULT_FRICTION, rgba=[0.85, 0.35, 0.2, 1.0], contype=1, conaffinity=1, condim=6,
            solref=list(OBJECT_SOLREF), solimp=list(OBJECT_SOLIMP),
        )  # fmt: skip
    return body
