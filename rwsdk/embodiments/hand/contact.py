"""Contact-preserving targets: fingertips the human has on an object stay on its surface, outside it.

For every object of the demo with a mesh (path or ``trimesh.Trimesh``; ``ObjectTrack.scale`` applied), the
signed distance of each human fingertip keypoint to the surface decides contact, with hysteresis: a tip enters
contact when it comes closer than ``on`` [m] (or is inside), and leaves it only when it is farther than ``off``
[m] (so a tip that hovers about ``on`` does not flicker). Defaults ``on`` = 10 mm, ``off`` = 15 mm: the TACO
take's human tips rest 0-6 mm from the roller while it is held (the tip keypoint is a skin vertex at the end of
the finger; a finger touching with its pad puts the tip vertex a few millimetres off), the index tip 7-14 mm, and
every tip is 15-110 mm away before the grasp. A tip in contact gets an extra position target for its robot
fingertip: the closest surface point, moved out along the face normal by the robot tip's collision radius (so
the sphere touches the surface instead of entering it). Distances: :class:`rwsdk.embodiments.hand.surface.Surface`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.hand.surface import Surface, object_mesh

ON, OFF = 0.010, 0.015  # [m] contact hysteresis (module docstring)

__all__ = ["ContactTargets", "Surfaces", "contact_targets", "half_spaces", "hysteresis", "object_mesh", "tip_gaps"]


@dataclass(frozen=True)
class ContactTargets:
    """mask (T, F) tips in contact; targets (T, F, 3) [m] palm frame (NaN where no contact); object per tip ('' none);
    human_gap (T, F) [m] signed distance of the human tip to the nearest surface (inf: no object)."""

    mask: NDArray[np.bool_]
    targets: NDArray[np.float64]
    objects: NDArray[np.str_]
    human_gap: NDArray[np.float64]


class Surfaces:
    """The demo's objects that have a mesh, each with its prepared :class:`Surface` (built once per retarget)."""

    def __init__(self, demo: Any, spacing: float = 0.002):
        self.items = [(obj, Surface.of(object_mesh(obj), spacing)) for obj in demo.objects if obj.mesh is not None]

    def closest(
        self, points_demo: NDArray[np.float64], valid: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.str_]]:
        """Nearest object surface to each point (T, F, 3) [m] of the demo frame, over every object with a mesh.

        Returns the signed distance (T, F) [m] (> 0 outside, inf: no object at that frame), closest points and
        outward face normals (T, F, 3) in the demo frame, and the object name per point ('' none).
        """
        T, F, _ = points_demo.shape
        best = np.full((T, F), np.inf)
        closest = np.full((T, F, 3), np.nan)
        normal = np.full((T, F, 3), np.nan)
        names = np.full((T, F), "", dtype=object)
        for obj, surf in self.items:
            ok = valid & np.asarray(obj.valid, bool) & np.isfinite(obj.poses).all(axis=(1, 2))
            ok &= np.isfinite(points_demo).all(axis=(1, 2))
            idx = np.flatnonzero(ok)
            if not idx.size:
                continue
            P = obj.poses[idx]
            inv = np.linalg.inv(P)
            local = np.einsum("tij,tkj->tki", inv[:, :3, :3], points_demo[idx]) + inv[:, None, :3, 3]
            sd, c, nrm = surf.query(local.reshape(-1, 3))
            sd, c, nrm = sd.reshape(len(idx), F), c.reshape(len(idx), F, 3), nrm.reshape(len(idx), F, 3)
            better = np.abs(sd) < np.abs(best[idx])
            rows, cols = np.nonzero(better)
            t = idx[rows]
            best[t, cols] = sd[rows, cols]
            closest[t, cols] = np.einsum("tij,tj->ti", P[rows, :3, :3], c[rows, cols]) + P[rows, :3, 3]
            normal[t, cols] = np.einsum("tij,tj->ti", P[rows, :3, :3], nrm[rows, cols])
            names[t, cols] = obj.name
        return best, closest, normal, names.astype(str)


def hysteresis(gap: NDArray[np.float64], valid: NDArray[np.bool_], on: float = ON, off: float = OFF) -> NDArray[np.bool_]:
    """(T, F) contact state from signed gaps (T, F) [m]: enter below ``on``, leave above ``off``; invalid frames reset."""
    T, F = gap.shape
    mask = np.zeros((T, F), dtype=bool)
    state = np.zeros(F, dtype=bool)
    for t in range(T):
        if not valid[t]:
            state[:] = False
            continue
        state = np.where(state, gap[t] <= off, gap[t] < on)
        mask[t] = state
    return mask


def to_palm(palm_poses: NDArray[np.float64], p: NDArray[np.float64], direction: bool = False) -> NDArray[np.float64]:
    """Points (or directions) (T, F, 3) of the demo frame in the palm frame (palm_poses (T, 4, 4))."""
    inv = np.linalg.inv(palm_poses)
    out = np.einsum("tij,tkj->tki", inv[:, :3, :3], np.nan_to_num(p))
    return out if direction else out + inv[:, None, :3, 3]


def contact_targets(
    surfaces: Surfaces,
    tips_demo: NDArray[np.float64],
    valid: NDArray[np.bool_],
    palm_poses: NDArray[np.float64],
    radii: NDArray[np.float64],
    on: float = ON,
    off: float = OFF,
) -> ContactTargets:
    """Contact targets for human fingertips ``tips_demo`` (T, F, 3) [m] in the demo frame.

    ``palm_poses`` (T, 4, 4): the robot palm in the demo frame; ``radii`` (F,) [m] fingertip sphere radii.
    """
    gap, closest, normal, names = surfaces.closest(tips_demo, valid)
    mask = hysteresis(gap, valid, on, off)
    surf = closest + normal * radii[None, :, None]
    targets = np.where(mask[..., None], to_palm(palm_poses, surf), np.nan)
    return ContactTargets(mask, targets, np.where(mask, names, ""), gap)


def half_spaces(
    surfaces: Surfaces,
    points_demo: NDArray[np.float64],
    valid: NDArray[np.bool_],
    palm_poses: NDArray[np.float64],
    radii: NDArray[np.float64],
    near: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_], NDArray[np.float64]]:
    """Tangent planes (palm frame) at the surface points nearest ``points_demo`` (T, F, 3), pushed out by ``radii``.

    Returns plane points (T, F, 3), unit normals (T, F, 3), active (T, F): points within ``near`` [m] or inside, and
    the points' signed distances (T, F) [m] (inf: no object).
    """
    gap, closest, normal, _ = surfaces.closest(points_demo, valid)
    c = to_palm(palm_poses, closest + normal * radii[None, :, None])
    n = to_palm(palm_poses, normal, direction=True)
    return c, n, np.isfinite(gap) & (gap < near), gap


def tip_gaps(
    surfaces: Surfaces, robot_tips_demo: NDArray[np.float64], valid: NDArray[np.bool_], radii: NDArray[np.float64]
) -> NDArray[np.float64]:
    """(T, F) [m] signed gap of each robot fingertip sphere to the nearest object: centre distance minus radius
    (negative: the sphere enters the object by that much; inf where no object)."""
    gap, _, _, _ = surfaces.closest(robot_tips_demo, valid)
    return gap - radii[None, :]
