"""Self-collision checking with coal through a Pinocchio ``GeometryModel``.

Two passes, exact and fast: the convex hulls of the meshes (qhull, coal ``Convex``) are tested first;
a hull contains its mesh, so "no hull pair intersects" proves the configuration collision-free (tens of
microseconds for a 7-DoF arm). Only when some hull pair intersects are the meshes themselves (coal
BVH) tested, so the answer is the mesh answer. (coal's ``buildConvexRepresentation`` is not used: it
treats the mesh triangles as a convex polytope, which misses real collisions on non-convex links.)

Pairs that are never checked:

- geometries on the same link or on links joined by a joint (parent / child links, counting
  through fixed joints, which Pinocchio merges into one joint frame): they touch by construction;
- pairs already in contact at the reference configuration (the model's neutral pose, within
  limits): these are modelling overlaps (e.g. a hand hull overlapping the last link), not events.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def hull_geometry(geometry: Any) -> Any:
    """A copy of ``geometry`` with every BVH mesh replaced by its convex hull (primitives kept)."""
    import coal

    hulls = geometry.clone()
    for obj in hulls.geometryObjects:
        geo = obj.geometry
        if isinstance(geo, coal.BVHModelBase) and geo.num_vertices >= 4:
            geo.buildConvexHull(True, "Qt")
            obj.geometry = geo.convex
    return hulls


def _adjacent(model: Any, ja: int, jb: int) -> bool:
    return ja == jb or model.parents[ja] == jb or model.parents[jb] == ja


def build_pairs(model: Any, geometry: Any, q_ref: np.ndarray) -> tuple[int, int]:
    """Register the checked collision pairs on ``geometry``.

    Args:
        model: the (reduced) ``pinocchio.Model`` the geometry is attached to.
        geometry: its ``pinocchio.GeometryModel`` (modified in place).
        q_ref: (nq,) reference configuration; pairs in collision there are dropped.

    Returns:
        (number of pairs kept, number dropped because in contact at q_ref).
    """
    import pinocchio as pin

    geometry.removeAllCollisionPairs()
    objs = geometry.geometryObjects
    for a in range(len(objs)):
        for b in range(a + 1, len(objs)):
            if not _adjacent(model, objs[a].parentJoint, objs[b].parentJoint):
                geometry.addCollisionPair(pin.CollisionPair(a, b))
    data = model.createData()
    gdata = pin.GeometryData(geometry)
    pin.computeCollisions(model, data, geometry, gdata, q_ref, False)
    in_contact = [k for k, r in enumerate(gdata.collisionResults) if r.isCollision()]
    pairs = [geometry.collisionPairs[k] for k in range(len(geometry.collisionPairs)) if k not in set(in_contact)]
    geometry.removeAllCollisionPairs()
    for p in pairs:
        geometry.addCollisionPair(p)
    return len(pairs), len(in_contact)


class CollisionChecker:
    """Self-collision test for configurations of one reduced model (hull broad phase, mesh narrow phase).

    ``geometry`` must already hold its collision pairs (:func:`build_pairs`).
    """

    def __init__(self, model: Any, geometry: Any):
        import pinocchio as pin

        self._pin = pin
        self.model = model
        self.geometry = geometry
        self.hulls = hull_geometry(geometry)
        self.hulls.removeAllCollisionPairs()
        for p in geometry.collisionPairs:
            self.hulls.addCollisionPair(p)
        self.data = model.createData()
        self.gdata = pin.GeometryData(geometry)
        self.hdata = pin.GeometryData(self.hulls)

    def in_collision(self, q_pin: np.ndarray) -> bool:
        """True when any checked pair of meshes intersects at pinocchio configuration ``q_pin`` (nq,)."""
        pin = self._pin
        pin.forwardKinematics(self.model, self.data, q_pin)
        pin.updateGeometryPlacements(self.model, self.data, self.hulls, self.hdata)
        if not pin.computeCollisions(self.hulls, self.hdata, False):
            return False
        pin.updateGeometryPlacements(self.model, self.data, self.geometry, self.gdata)
        for k, res in enumerate(self.hdata.collisionResults):
            if res.isCollision() and pin.computeCollision(self.geometry, self.gdata, k):
                return True
        return False

    def colliding_pairs(self, q_pin: np.ndarray) -> list[tuple[str, str]]:
        """Names of the mesh pairs in collision at ``q_pin`` (for reports)."""
        self._pin.computeCollisions(self.model, self.data, self.geometry, self.gdata, q_pin, False)
        out = []
        for k, res in enumerate(self.gdata.collisionResults):
            if res.isCollision():
                p = self.geometry.collisionPairs[k]
                out.append((self.geometry.geometryObjects[p.first].name, self.geometry.geometryObjects[p.second].name))
        return out
