"""Hand-object interaction of a whole-body retarget: contacts from the human, the object in the robot's world.

Contacts: a hand touches an object on a frame when one of its joints (the wrist and, when the body track has
them, the SMPL-H finger joints) is within ``on`` (default 3 cm) of the object's mesh surface (inside counts as
0), and it lets go when all of them are farther than ``off`` (5 cm; hysteresis). Runs shorter than
``min_frames`` are dropped and gaps shorter than ``gap`` filled (:func:`rwsdk.core.runs.true_runs`). The
contact point of a run is held on the object: the closest surface point to the human palm (the mean of the
wrist and the four knuckles; the wrist without finger joints), as the median over the run in the object's
frame, projected back onto the surface.

Scale policy (``object_scale``, the spec's ``[interaction]`` or a retarget option):

- ``"keep"`` (default): the object keeps its size. Its pose is the human's, translated by ``D(t)``: the
  offset between the robot's scaled wrist targets and the human wrists (their mid-point when both hands
  touch it). ``D`` changes only while a hand touches the object (held before, after and between contacts,
  so a resting object stays still); its vertical part is blended in with the lift
  ``w = clip((z - z_rest) / span, 0, 1)`` over the contact run's resting height, so an object on the floor
  stays on the floor until the hands raise it; ``span`` is ``lift`` (0.2 m) or, when the robot's hands are
  farther above or below the human's, 4 x that offset (at most 0.9 x the run's rise), so blending it in never makes
  the object rise more than ~1.25 x as fast as the human lifts it. The hands then adapt: the interaction rows of the solver
  pull the robot's hand contact points to the contact points on the object.
- ``"robot"``: the object is scaled by the robot's leg scale (mesh and contact points about the object's
  origin) and placed the same way, its resting height scaled about the floor.

An object no hand touches is placed like the body's root: its horizontal position scaled by the leg scale
about the canonical origin, its height kept.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.core.runs import true_runs
from rwsdk.errors import ValidationError

SIDES = ("left", "right")
_FINGERS = ("index", "middle", "pinky", "ring", "thumb")


def finger_joints(side: str) -> tuple[str, ...]:
    """The 15 SMPL-H finger joint names of hand ``side``."""
    return tuple(f"{side}_{f}{k}" for f in _FINGERS for k in (1, 2, 3))


def palm_joints(side: str) -> tuple[str, ...]:
    """Wrist and the four knuckles of ``side``: their mean is the palm point."""
    return (f"{side}_wrist", *(f"{side}_{f}1" for f in ("index", "middle", "ring", "pinky")))


@dataclass(frozen=True)
class ObjectGeometry:
    """An object's mesh (trimesh, object frame [m], already scaled) and its convex hull as planes (P, 4) ``[n, d]``
    (inside: ``n . y < d``); ``watertight``: whether the mesh's own inside/outside test is used."""

    mesh: Any
    planes: NDArray[np.float64]
    watertight: bool

    @classmethod
    def of(cls, mesh: Any) -> ObjectGeometry:
        mesh = mesh.copy()
        mesh.merge_vertices()
        hull = mesh.convex_hull
        n = np.asarray(hull.face_normals, float)
        d = np.einsum("ij,ij->i", n, np.asarray(hull.triangles_center, float))
        planes = np.unique(np.round(np.c_[n, d], 9), axis=0)  # coplanar triangles: one plane
        return cls(mesh, np.ascontiguousarray(planes), bool(mesh.is_watertight))

    def hull_bound(self, local: NDArray[np.float64]) -> NDArray[np.float64]:
        """(N,) [m] the largest hull-plane distance of points (N, 3) (object frame): < 0 inside the convex hull; for a
        point outside it, a lower bound of its distance to the hull, so to the mesh (the mesh lies in its hull)."""
        pts = np.asarray(local, float).reshape(-1, 3)
        return (pts @ self.planes[:, :3].T - self.planes[:, 3]).max(axis=1)

    def signed_distance(self, local: NDArray[np.float64], reach: float | None = None) -> NDArray[np.float64]:
        """(N,) [m] signed distance of points (N, 3) in the object frame to the mesh surface, > 0 outside.

        Magnitude: the distance to the mesh surface; sign: the mesh's inside test when it is watertight, else the
        convex hull's (a point inside the hull counts as inside). With ``reach`` [m], a point whose
        :meth:`hull_bound` exceeds it is not queried (trimesh's exact query is slowest for points far from a dense
        mesh): its value is that bound, > ``reach`` and <= the true distance."""
        import trimesh

        pts = np.asarray(local, float).reshape(-1, 3)
        bound = self.hull_bound(pts)
        out = bound.copy()
        near = np.ones(len(pts), bool) if reach is None else bound <= reach
        if not near.any():
            return out
        q = pts[near]
        if self.watertight:
            out[near] = -np.asarray(trimesh.proximity.signed_distance(self.mesh, q), float)
        else:
            _, dist, _ = trimesh.proximity.closest_point(self.mesh, q)
            out[near] = np.where(bound[near] < 0.0, -dist, dist)
        return out

    def closest(self, local: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Closest surface points (N, 3) to ``local`` (N, 3) and the outward normals there (N, 3), object frame."""
        import trimesh

        pts, _, tri = trimesh.proximity.closest_point(self.mesh, np.asarray(local, float).reshape(-1, 3))
        normals = np.asarray(self.mesh.face_normals, float)[tri]
        return np.asarray(pts, float), normals


def to_local(poses: NDArray[np.float64], points: NDArray[np.float64]) -> NDArray[np.float64]:
    """Points (T, ..., 3) in the world -> each frame's object frame (poses (T, 4, 4))."""
    R, p = poses[:, :3, :3], poses[:, :3, 3]
    shape = points.shape
    flat = points.reshape(shape[0], -1, 3) - p[:, None]
    return np.einsum("tji,tkj->tki", R, flat).reshape(shape)


def hysteresis(dist: NDArray[np.float64], on: float, off: float, min_frames: int, gap: int) -> NDArray[np.bool_]:
    """(T,) contact mask from a distance (T,) [m]: enters below ``on``, leaves above ``off``; short gaps filled,
    short runs dropped."""
    mask = np.zeros(len(dist), bool)
    state = False
    for t, d in enumerate(dist):
        state = d <= on if not state else d <= off
        mask[t] = state
    n = len(mask)
    for a, b in true_runs(~mask):
        if 0 < a and b < n and b - a < gap:
            mask[a:b] = True
    for a, b in true_runs(mask):
        if b - a < min_frames:
            mask[a:b] = False
    return mask


def hand_contacts(
    joints: NDArray[np.float64], poses: NDArray[np.float64], geom: ObjectGeometry, *, on: float = 0.03,
    off: float = 0.05, min_frames: int = 5, gap: int = 3,
) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:  # fmt: skip
    """(T,) contact mask of one hand and its distance (T,) [m] (the nearest of its joints (T, H, 3), world; a frame
    whose joints are all farther than ``off`` from the object's hull gets a lower bound above ``off``)."""
    if not 0 <= on <= off:
        raise ValidationError("interaction contact thresholds", "0 <= on <= off [m]", f"on={on}, off={off}")
    local = to_local(poses, joints)
    d = geom.signed_distance(local.reshape(-1, 3), reach=off).reshape(local.shape[:2]).min(axis=1)
    return hysteresis(np.maximum(d, 0.0), on, off, min_frames, gap), d


def locked_points(
    palm: NDArray[np.float64], poses: NDArray[np.float64], mask: NDArray[np.bool_], geom: ObjectGeometry
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per frame the held contact point (T, 3) and outward normal (T, 3) in the object frame (NaN outside contact):
    one point per contact run, the median of the palm's closest surface points, projected onto the surface."""
    pts, normals = np.full((len(mask), 3), np.nan), np.full((len(mask), 3), np.nan)
    runs = true_runs(mask)
    if not runs:
        return pts, normals
    local = to_local(poses, palm)
    for a, b in runs:
        near, _ = geom.closest(local[a:b])
        c, n = geom.closest(np.median(near, axis=0)[None])
        pts[a:b], normals[a:b] = c[0], n[0]
    return pts, normals


def place_object(
    poses: NDArray[np.float64],
    human_hands: NDArray[np.float64],
    robot_hands: NDArray[np.float64],
    contact: NDArray[np.bool_],
    floor: float,
    scale: float,
    leg_scale: float,
    *,
    lift: float = 0.2,
) -> NDArray[np.float64]:
    """(T, 4, 4) object poses in the robot's world (module docstring).

    Args:
        poses: (T, 4, 4) the human's object poses; human_hands, robot_hands: (T, 2, 3) [m] the human wrists and the
            robot's scaled wrist targets; contact: (2, T) left / right hand contact; floor: [m] floor height;
        scale: the object's scale (1 keeps its size); leg_scale: the body's leg scale; lift: [m] the shortest lift
            over which the vertical offset is blended in (per contact run: 4 x the largest offset to blend, so the
            object rises at most ~1.25 x as fast as the human's, but at most 0.9 x the run's rise, so a lifted
            object ends up where the robot's hands hold it).
    """
    T = len(poses)
    out = poses.copy()
    anyc = contact.any(axis=0)
    if not anyc.any():
        out[:, :2, 3] *= leg_scale
        return out
    both = contact.all(axis=0)
    w_hand = np.where(both[:, None], 0.5, contact.T.astype(float))  # (T, 2) weights of the touching hands
    w_hand = w_hand / np.maximum(w_hand.sum(axis=1, keepdims=True), 1e-12)
    d_hands = np.einsum("tk,tkj->tj", w_hand, robot_hands - human_hands)  # (T, 3)
    # held outside contact; a frame where the touching hands change (one lets go) steps by the previous frame's hands
    d = np.empty((T, 3))
    cur = None
    for t in range(T):
        if anyc[t]:
            if cur is None:
                cur = d_hands[t].copy()
            elif anyc[t - 1]:
                cur = cur + w_hand[t - 1] @ (robot_hands[t] - human_hands[t] - robot_hands[t - 1] + human_hands[t - 1])
        d[t] = d_hands[int(np.argmax(anyc))] if cur is None else cur
    z = poses[:, 2, 3]
    runs = true_runs(anyc)
    rest, span = np.empty(T), np.empty(T)
    for k, (a, _) in enumerate(runs):  # each contact run starts from where the object rests (held until the next)
        rest[0 if k == 0 else a :] = z[a]
    d_rest = (scale - 1.0) * (rest - floor)  # "robot": the resting height scaled about the floor
    for k, (a, b) in enumerate(runs):  # the blend's span: >= 4 x the offset it blends in, within the run's rise
        need = max(lift, 4.0 * float(np.abs(d[a:b, 2] - d_rest[a:b]).max()))
        span[0 if k == 0 else a :] = max(lift, min(need, 0.9 * float(z[a:b].max() - z[a])))
    w = np.clip((z - rest) / span, 0.0, 1.0)
    out[:, :2, 3] += d[:, :2]
    out[:, 2, 3] += (1.0 - w) * d_rest + w * d[:, 2]
    return out


@dataclass(frozen=True)
class ObjectInteraction:
    """One object through a humanoid retarget.

    Attributes:
        name: the object's name; scale: applied to its mesh (1: kept); geometry: the (scaled) mesh and hull (None:
        the object has no mesh, nothing touches it);
        poses: (T, 4, 4) in the robot's world; human_poses: (T, 4, 4) the demo's; contact: (2, T) left / right;
        points, normals: (2, T, 3) the held contact points and outward normals in the object frame (NaN outside contact);
        human_distance: (2, T) [m] the human hands' distance to the surface.
    """

    name: str
    scale: float
    geometry: ObjectGeometry | None
    poses: NDArray[np.float64]
    human_poses: NDArray[np.float64]
    contact: NDArray[np.bool_]
    points: NDArray[np.float64]
    normals: NDArray[np.float64]
    human_distance: NDArray[np.float64]

    def hand_targets(self, radius: NDArray[np.float64]) -> NDArray[np.float64]:
        """(2, T, 3) [m] world targets of the hand contact points: the held point pushed out by the hand's radius."""
        local = self.points + self.normals * np.asarray(radius, float)[:, None, None]
        R, p = self.poses[:, :3, :3], self.poses[:, :3, 3]
        return np.einsum("tij,stj->sti", R, local) + p[None]
