"""Sphere proxies of a humanoid's collision geometry, for self-collision avoidance inside the IK.

Each collision geometry (mesh, box, cylinder or sphere, as Pinocchio loaded it with coal) becomes a
few spheres that together contain every vertex (see :func:`_fit`): the vertices are binned in a grid
aligned with their principal axes and each occupied cell's sphere reaches its farthest vertex. The
spheres cover the vertices, so they are somewhat fatter than the meshes (by up to about half a cell).

Pairs: every sphere of geometry a against every sphere of geometry b for the collision pairs the
self-collision check uses (:mod:`rwsdk.embodiments.humanoid.collision`: non-adjacent links, SRDF exclusions,
pairs touching at the standing posture removed), minus sphere pairs already overlapping at the
standing posture (the proxies cannot separate those).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.humanoid.model import HumanoidModel


@dataclass(frozen=True)
class SelfSpheres:
    """S spheres: ``joint`` (S,) Pinocchio joint ids, ``center`` (S, 3) [m] in that joint's frame,
    ``radius`` (S,) [m]; ``pairs`` (P, 2) sphere indices to keep apart, by their radius sum less
    ``allowance`` [m] (the spheres are fatter than the meshes); ``group`` (S,): the geometry each
    sphere covers (the solver checks a bounding sphere per geometry first)."""

    joint: NDArray[np.int64]
    center: NDArray[np.float64]
    radius: NDArray[np.float64]
    pairs: NDArray[np.int64]
    allowance: float = 0.0
    group: NDArray[np.int64] | None = None  # (S,) the collision geometry each sphere covers

    def distances(self) -> NDArray[np.float64]:
        """(P,) [m] the centre distance each pair must keep."""
        return self.radius[self.pairs].sum(axis=1) - self.allowance

    def groups(self) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
        """Broad phase: per geometry a bounding sphere of its spheres, ``(joint (G,), centre (G, 3),
        radius (G,), group pairs (Q, 2), ranges (Q, 2))``; ``ranges[k]`` is the [start, stop) of group
        pair k's sphere pairs in :attr:`pairs`, which must be sorted by group pair (:func:`self_spheres`
        sorts them)."""
        group = np.zeros(len(self.radius), np.int64) if self.group is None else self.group
        ids, inverse = np.unique(group, return_inverse=True)
        joint = np.empty(len(ids), np.int64)
        centre = np.empty((len(ids), 3))
        radius = np.empty(len(ids))
        for g in range(len(ids)):
            sel = inverse == g
            joint[g] = self.joint[sel][0]
            centre[g] = self.center[sel].mean(axis=0)
            radius[g] = float((np.linalg.norm(self.center[sel] - centre[g], axis=1) + self.radius[sel]).max())
        gp = inverse[self.pairs] if len(self.pairs) else np.zeros((0, 2), np.int64)
        keys, start = np.unique(gp[:, 0] * len(ids) + gp[:, 1], return_index=True)
        if len(keys) and not (np.diff(gp[:, 0] * len(ids) + gp[:, 1]) >= 0).all():
            raise ValueError("SelfSpheres.pairs must be sorted by group pair")
        stop = np.r_[start[1:], len(gp)]
        return joint, centre, radius, np.c_[keys // len(ids), keys % len(ids)].astype(np.int64), np.c_[start, stop]


def _vertices(geometry) -> NDArray[np.float64] | None:
    """Vertices (n, 3) of a coal geometry in its own frame (primitive shapes sampled on their surface)."""
    name = type(geometry).__name__
    if name.startswith("BVHModel"):
        return np.asarray(geometry.vertices(), float)
    if name == "Sphere":
        return np.zeros((1, 3))
    if name == "Box":
        h = np.asarray(geometry.halfSide, float)
        return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    if name in ("Cylinder", "Capsule"):
        a = np.linspace(0.0, 2 * np.pi, 16, endpoint=False)
        ring = np.c_[geometry.radius * np.cos(a), geometry.radius * np.sin(a)]
        z = geometry.halfLength + (geometry.radius if name == "Capsule" else 0.0)
        return np.vstack([np.c_[ring, np.full(16, -z)], np.c_[ring, np.full(16, z)]])
    return None


def _fit(points: NDArray[np.float64], extra: float, cell: float) -> tuple[NDArray, NDArray]:
    """Centres (n, 3) and radii (n,) of spheres covering ``points`` (n, 3): the points are binned in a grid
    of ``cell`` [m] aligned with their principal axes (at most 4 cells along an axis) and each occupied
    cell gets a sphere at its points' centroid with the radius of its farthest point (``extra`` [m] is
    added to every radius: a sphere primitive's own radius)."""
    mean = points.mean(axis=0)
    if len(points) < 4:
        return mean[None], np.array([extra + float(np.linalg.norm(points - mean, axis=1).max())])
    _, _, vt = np.linalg.svd(points - mean, full_matrices=False)
    local = (points - mean) @ vt.T
    lo, hi = local.min(axis=0), local.max(axis=0)
    n = np.clip(np.ceil((hi - lo) / cell), 1, 4).astype(int)
    idx = np.minimum(((local - lo) / np.maximum(hi - lo, 1e-9) * n).astype(int), n - 1)
    key = (idx[:, 0] * n[1] + idx[:, 1]) * n[2] + idx[:, 2]
    centres, radii = [], []
    for k in np.unique(key):
        sel = points[key == k]
        c = sel.mean(axis=0)
        centres.append(c)
        radii.append(extra + float(np.linalg.norm(sel - c, axis=1).max()))
    return np.array(centres), np.array(radii)


def self_spheres(
    hm: HumanoidModel,
    geometry,
    cell: float = 0.06,
    slack: float = 0.03,
    allowance: float = 0.01,
    samples: int = 5000,
    seed: int = 0,
    cache: bool = True,
) -> SelfSpheres:
    """Sphere proxies and pairs from ``geometry`` = (coal geometry model, data) of
    :func:`rwsdk.embodiments.humanoid.collision.collision_model` (see the module docstring for the parameters).

    ``samples`` random configurations find the geometry pairs that can collide (500 missed pairs a walk
    brings together: H1's left elbow and hip pitch link, 215 of 994 CMU frames); that takes 4-16 s per robot,
    so the result is cached on disk (:func:`cache_dir`) under a digest of the model, the geometry and the
    parameters (``cache=False``: always computed).
    """
    params = (cell, slack, allowance, samples, seed)
    key = _digest(hm, geometry, params)
    path = cache_dir() / f"spheres-{key}.npz"
    if cache and path.is_file():
        return _load(path)
    spheres = _build(hm, geometry, *params)
    if cache:
        _save(path, spheres)
    return spheres


def cache_dir() -> Path:
    """Where sphere models are cached: ``rwsdk-humanoids`` in the temp directory (:func:`tempfile.gettempdir`)."""
    import tempfile

    return Path(tempfile.gettempdir()) / "rwsdk-humanoids"


def _digest(hm: HumanoidModel, geometry, params: tuple) -> str:
    """Content digest of what :func:`_build` depends on: the kinematic tree, limits, standing posture,
    collision geometry and pairs, the parameters and the versions of Pinocchio and coal."""
    import hashlib

    import coal
    import pinocchio as pin

    geom, _ = geometry
    h = hashlib.sha256(repr((params, pin.__version__, getattr(coal, "__version__", ""), list(hm.model.names))).encode())
    h.update(np.asarray(hm.model.parents, np.int64).tobytes())
    for M in hm.model.jointPlacements:
        h.update(np.asarray(M.homogeneous, float).tobytes())
    for arr in (hm.lower, hm.upper, hm.q_home):
        h.update(np.ascontiguousarray(arr, float).tobytes())
    for go in geom.geometryObjects:
        verts = _vertices(go.geometry)
        h.update(repr((go.name, int(go.parentJoint), type(go.geometry).__name__)).encode())
        h.update(np.asarray(go.placement.homogeneous, float).tobytes())
        if verts is not None:
            h.update(np.ascontiguousarray(verts, float).tobytes())
    h.update(np.array([(cp.first, cp.second) for cp in geom.collisionPairs], np.int64).tobytes())
    return h.hexdigest()[:20]


def _save(path: Path, spheres: SelfSpheres) -> None:
    """Write ``spheres`` to ``path`` atomically (concurrent processes never read a half-written file)."""
    import os

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.stem}.{os.getpid()}.tmp.npz")
    fields = {f.name: getattr(spheres, f.name) for f in dataclasses.fields(spheres) if getattr(spheres, f.name) is not None}
    np.savez(tmp, **fields)
    os.replace(tmp, path)


def _load(path: Path) -> SelfSpheres:
    with np.load(path) as z:
        return SelfSpheres(
            z["joint"], z["center"], z["radius"], z["pairs"], float(z["allowance"]), z["group"] if "group" in z else None
        )


def _build(
    hm: HumanoidModel, geometry, cell: float, slack: float, allowance: float, samples: int, seed: int
) -> SelfSpheres:  # fmt: skip
    """:func:`self_spheres` without the cache."""
    import pinocchio as pin

    geom, _ = geometry
    colliding = _colliding_pairs(hm, geometry, samples, seed)
    first: dict[int, list[int]] = {}
    joint, centre, radius, group = [], [], [], []
    for g, go in enumerate(geom.geometryObjects):
        verts = _vertices(go.geometry)
        if verts is None:
            continue
        extra = float(go.geometry.radius) if type(go.geometry).__name__ == "Sphere" else 0.0
        local = verts @ go.placement.rotation.T + go.placement.translation  # in the parent joint's frame
        c, r = _fit(local, extra, cell)
        first[g] = list(range(len(radius), len(radius) + len(r)))
        joint += [int(go.parentJoint)] * len(r)
        group += [g] * len(r)
        centre += list(c)
        radius += list(r)
    joint_a, centre_a, radius_a = np.array(joint, np.int64), np.array(centre).reshape(-1, 3), np.array(radius)
    data = hm.model.createData()
    pin.forwardKinematics(hm.model, data, hm.q_home)
    world = np.array([data.oMi[int(j)].act(c) for j, c in zip(joint_a, centre_a, strict=True)]).reshape(-1, 3)
    pairs = []
    for cp in colliding:
        for a in first.get(cp.first, []):
            for b in first.get(cp.second, []):
                if np.linalg.norm(world[a] - world[b]) > radius_a[a] + radius_a[b] + slack:
                    pairs.append((a, b))
    group_a = np.array(group, np.int64)
    pairs_a = np.array(pairs, np.int64).reshape(-1, 2)
    gp = group_a[pairs_a]
    pairs_a = pairs_a[np.lexsort((pairs_a[:, 1], pairs_a[:, 0], gp[:, 1], gp[:, 0]))]  # by group pair
    spheres = SelfSpheres(joint_a, centre_a, radius_a, pairs_a, allowance, group_a)
    return _reachable(hm, spheres, 4 * samples, seed)


def _colliding_pairs(hm: HumanoidModel, geometry, samples: int, seed: int) -> list:
    """The collision pairs of ``geometry`` that collide (coal, exact meshes) in at least one of ``samples``
    uniform random joint configurations."""
    import pinocchio as pin

    geom, gdata = geometry
    data = hm.model.createData()
    hit = np.zeros(len(geom.collisionPairs), bool)
    q = hm.q_home.copy()
    for qj in np.random.default_rng(seed).uniform(hm.lower, hm.upper, size=(samples, hm.dof)):
        q[7:] = qj
        pin.computeCollisions(hm.model, data, geom, gdata, q, False)
        hit |= np.array([r.isCollision() for r in gdata.collisionResults])
    return [cp for cp, h in zip(geom.collisionPairs, hit, strict=True) if h]


def _reachable(hm: HumanoidModel, spheres: SelfSpheres, samples: int, seed: int) -> SelfSpheres:
    """``spheres`` keeping only the pairs some of ``samples`` uniform random joint configurations overlap."""
    from rwsdk.embodiments.humanoid.flat import flatten
    from rwsdk.embodiments.humanoid.kernels import pair_hits

    flat = flatten(hm, spheres)
    first = flat.kin[4].shape[0] - len(spheres.radius)
    qs = np.random.default_rng(seed).uniform(hm.lower, hm.upper, size=(samples, hm.dof))
    hits = pair_hits(qs, flat.kin, first)
    return dataclasses.replace(spheres, pairs=spheres.pairs[hits > 0])  # (keeps their order)
