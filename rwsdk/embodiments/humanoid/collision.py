"""Self-collision check of a solved sequence with the model file's collision geometry (Pinocchio + coal).

Pairs checked: every pair of collision geometries on different links, minus pairs on adjacent links
(parent/child joints), minus the SRDF's ``disable_collisions`` pairs when the spec names an SRDF,
and minus the pairs already in contact at the standing posture (overlapping
shells of the model file, not motion). MJCF models are checked the same way when Pinocchio loads
their collision geometry; a model without collision geometry gives ``None`` (not checked).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.humanoid.model import HumanoidModel


def collision_model(hm: HumanoidModel, path: Path, package_dirs: tuple[str, ...], fmt: str, srdf: Path | None = None):
    """(geometry model, geometry data) with the pairs described above, or None without geometry;
    ``srdf``: the robot's SRDF, whose ``disable_collisions`` pairs are removed too."""
    import pinocchio as pin

    model = hm.model
    if fmt == "urdf":
        geom = pin.buildGeomFromUrdf(model, str(path), pin.GeometryType.COLLISION, package_dirs=list(package_dirs))
    else:
        geom = pin.buildGeomFromMJCF(model, str(path), pin.GeometryType.COLLISION)
    if geom.ngeoms < 2:
        return None
    geom.addAllCollisionPairs()
    parents = model.parents
    keep = []
    for cp in geom.collisionPairs:
        j1, j2 = geom.geometryObjects[cp.first].parentJoint, geom.geometryObjects[cp.second].parentJoint
        if j1 != j2 and parents[j1] != j2 and parents[j2] != j1:
            keep.append(cp)
    geom.removeAllCollisionPairs()
    for cp in keep:
        geom.addCollisionPair(cp)
    if srdf is not None:
        pin.removeCollisionPairs(model, geom, str(srdf))
    gdata = geom.createData()
    data = model.createData()
    pin.computeCollisions(model, data, geom, gdata, hm.q_home, False)
    touching = [geom.collisionPairs[i] for i, r in enumerate(gdata.collisionResults) if r.isCollision()]
    for cp in touching:
        geom.removeCollisionPair(cp)
    return geom, geom.createData()


def self_collision_frames(hm: HumanoidModel, geometry, qs: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(T,) True where some checked pair collides at configuration ``qs[t]`` (T, nq)."""
    import pinocchio as pin

    geom, gdata = geometry
    data = hm.model.createData()
    return np.array([pin.computeCollisions(hm.model, data, geom, gdata, q, True) for q in qs])
