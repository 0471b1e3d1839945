"""Grasp site from the object's mesh: where and across what a parallel gripper closes on a held object.

A human hand wraps an object; a parallel gripper must close across a part thin enough for its jaws, at the
place the hand holds it. The whole-hand construction (:mod:`rwsdk_grasp.frames`) puts the TCP 4 cm in front
of the palm and closes along the palm's width, which suits a box in a whole-hand grasp but not a handle: on the
real TACO take (a hand hooks its fingers over a roller's 2.5 cm handle plate from above) that TCP sits 1-2 cm
outside the plate and the fingers would close along its 10 cm width. For each ``hold`` segment of the object
(object frame throughout, so the site rides with the object):

- *contact centroid* ``c``: the mean of the hand keypoints that come within ``contact`` [m] of the mesh
  surface over the hold's frames (trimesh closest points; the mesh need not be watertight);
- *closing axis* ``d``: the direction of least width of the mesh surface within ``patch`` [m] of ``c`` (the
  object's local thin part: the plate's thickness, not the whole object's narrowest width), the widths measured
  over about 2000 directions and refined as in :mod:`rwsdk_grasp.align`; its sign the one nearest the human's
  closing axis;
- *approach axis* ``a``: the human gripper's approach axis (z) at the hold's first frame made perpendicular to
  ``d`` (the gripper comes in from where the hand came in); with ``approach="surface"`` then the inward normal
  of the face that line enters the mesh through, made perpendicular to ``d`` (the jaws enter square to the
  surface instead of at the hand's tilt);
- *site*: ``c`` moved onto the centre of the local chord along ``d`` (mid-way between the two faces the jaws
  touch), then along ``a`` to ``depth`` [m] inside the surface where the approach line through it enters the
  mesh (a ray cast: a pinch at the very edge lets the object swing about the closing axis, a deeper one puts the
  object against the gripper's palm), re-centred on the chord there;
- *poses*: from the frame the gripper starts closing until it is open again, the gripper is the site carried
  by the object (``T_obj(t) @ S``); before that, a straight approach of ``standoff`` [m] along ``a`` during
  the ``approach`` [s] before closing, blended (smoothstep, position and rotation) from the human's path over
  the ``blend`` [s] before that; after the release the same path mirrored (leaving along ``-a``);
- *closing*: ``close_lead`` [s] (default 0.3) moves the closing ramp that much earlier (the gripper reaches the
  site that much earlier), so the fingers have closed on the still object before the human starts lifting it
  (a linkage gripper takes 0.2-0.5 s to close). On the TACO take, with the replay's closed-loop set-down
  (rwsdk_mujoco.setdown), 0.3 s is what keeps xarm7's grip through the carry (without it the roller slides out of
  the jaws at lift-off) and costs no other arm (7/7 with it, 6/7 without; docs/simulation.md, "Real captures").

What was chosen is returned per segment (:class:`GraspSite`) and recorded by ``robowheel_grasp`` in the
canonical actions' metadata (``grasp_site``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation, Slerp

from rwsdk.core import HOIDemo, Segment
from rwsdk.errors import ValidationError
from rwsdk_grasp._inputs import usable
from rwsdk_grasp.align import _DIRS, _refine, width

OPTIONS = ("site_contact", "site_patch", "site_depth", "site_standoff", "site_approach_s", "site_blend_s", "site_close_lead",
           "site_approach")  # fmt: skip
SURFACE_SAMPLES = 20000  # area-weighted points on the mesh surface (fixed seed) for the local widths


@dataclass(frozen=True)
class GraspSite:
    """The grasp site of one hold segment (object frame; ``site`` None and a ``reason`` when none was chosen).

    Attributes:
        segment: index of the hold segment among the segments given.
        site: (4, 4) gripper pose in the object frame (z approach, y closing, origin the TCP); None when not applied.
        contact_points: hand keypoint samples within ``contact`` of the mesh that made the centroid.
        local_width: [m] the mesh's extent along the closing axis within ``patch`` of the site.
        human_width: [m] the mesh's extent within ``patch`` of the site along the human's closing axis.
        tcp_outside: [m] distance from the human's TCP (hold start) to the mesh surface, for comparison.
        grasp_frame, release_frame: first frame with the fingers closing, first frame open again.
        reason: why no site was chosen ("" when one was).
        options: the options it was chosen with.
    """

    segment: int
    site: NDArray[np.float64] | None
    contact_points: int
    local_width: float = float("nan")
    human_width: float = float("nan")
    tcp_outside: float = float("nan")
    grasp_frame: int = -1
    release_frame: int = -1
    reason: str = ""
    options: dict[str, float | str] = field(default_factory=dict)

    def as_dict(self) -> dict[str, object]:
        site = self.site
        return {
            "segment": self.segment, "contact_points": self.contact_points, "reason": self.reason,
            "position_in_object_m": None if site is None else site[:3, 3].tolist(),
            "closing_axis_in_object": None if site is None else site[:3, 1].tolist(),
            "approach_axis_in_object": None if site is None else site[:3, 2].tolist(),
            "local_width_m": self.local_width, "human_closing_width_m": self.human_width,
            "human_tcp_to_surface_m": self.tcp_outside, "grasp_frame": self.grasp_frame,
            "release_frame": self.release_frame, "options": dict(self.options),
        }  # fmt: skip


def _surface(mesh: object) -> NDArray[np.float64]:
    """(N, 3) points on the mesh surface: its vertices and :data:`SURFACE_SAMPLES` area-weighted samples (seed 0)."""
    import trimesh

    pts, _ = trimesh.sample.sample_surface(mesh, SURFACE_SAMPLES, seed=0)
    return np.vstack([np.asarray(pts, float), np.asarray(mesh.vertices, float)])  # type: ignore[attr-defined]


def local_chord(surface: NDArray[np.float64], point: NDArray[np.float64], patch: float, d: NDArray[np.float64] | None = None
                ) -> tuple[NDArray[np.float64], float, NDArray[np.float64]]:  # fmt: skip
    """The direction of least width (or ``d``) of the ``surface`` points (N, 3) within ``patch`` [m] of ``point``,
    that width [m], and ``point`` moved along it onto the chord's centre.

    Raises:
        ValidationError: fewer than 4 surface points lie within ``patch`` of ``point``.
    """
    near = surface[np.linalg.norm(surface - point, axis=1) < patch]
    if len(near) < 4:
        raise ValidationError("grasp_site.site_patch", f"a patch holding mesh surface points near {point.round(3)}",
                              f"{len(near)} points within {patch} m")  # fmt: skip
    if d is None:
        d = _refine(near, _DIRS[int(np.argmin(width(near, _DIRS)))])
    proj = near @ d
    centre = point + (0.5 * (proj.min() + proj.max()) - point @ d) * d
    return d, float(proj.max() - proj.min()), centre


def _smooth(u: float) -> float:
    u = min(1.0, max(0.0, u))
    return u * u * (3.0 - 2.0 * u)


def _approach_path(
    out: NDArray[np.float64], human: NDArray[np.float64], grasp: NDArray[np.float64], anchor: int, step: int,
    fps: float, standoff: float, approach_s: float, blend_s: float, ok: NDArray[np.bool_],
) -> None:  # fmt: skip
    """Write the approach (``step`` -1: frames before ``anchor``) or the retreat (+1: after it) into ``out``: straight
    along the grasp's z for ``approach_s`` seconds, blended from ``human`` over ``blend_s`` seconds before that."""
    n = len(out)
    pre = grasp.copy()
    pre[:3, 3] -= standoff * grasp[:3, 2]
    k = anchor + step
    while 0 <= k < n:
        s = abs(k - anchor) / fps  # [s] from the grasp (release)
        if s > approach_s + blend_s or not ok[k]:
            break
        if s <= approach_s:
            pose = grasp.copy()
            pose[:3, 3] = grasp[:3, 3] - standoff * (s / approach_s) * grasp[:3, 2]
        else:
            w = _smooth(1.0 - (s - approach_s) / blend_s)  # 1 at the pre-grasp point, 0 on the human's path
            rot = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([human[k, :3, :3], pre[:3, :3]])))([w])
            pose = np.eye(4)
            pose[:3, :3] = rot.as_matrix()[0]
            pose[:3, 3] = (1.0 - w) * human[k, :3, 3] + w * pre[:3, 3]
        out[k] = pose
        k += step


def grasp_site(
    demo: HOIDemo, side: str, poses: NDArray[np.float64], closure: NDArray[np.float64], segments: tuple[Segment, ...],
    object_name: str, *, contact: float = 0.012, patch: float = 0.03, depth: float = 0.01, standoff: float = 0.10,
    approach_s: float = 1.0, blend_s: float = 1.0, close_lead: float = 0.3, approach: str = "human",
) -> tuple[NDArray[np.float64], NDArray[np.float64], list[GraspSite]]:  # fmt: skip
    """Gripper poses ``poses`` (T, 4, 4) (z approach, y closing) moved onto a grasp site of the object's mesh in every
    ``hold`` segment of ``object_name`` (see the module doc); returns the new poses, the closure (T,) with each
    closing ramp ``close_lead`` [s] earlier, and what was chosen.

    Raises:
        ValidationError: the object is not in the demo or has no mesh, or an option is out of range.
    """
    for name, value, lo, hi in (("site_contact", contact, 1e-4, 0.05), ("site_patch", patch, 5e-3, 0.2),
                                ("site_depth", depth, 0.0, 0.1), ("site_standoff", standoff, 0.0, 0.3),
                                ("site_approach_s", approach_s, 1e-3, 5.0), ("site_blend_s", blend_s, 1e-3, 5.0),
                                ("site_close_lead", close_lead, 0.0, 2.0)):  # fmt: skip
        if not (isinstance(value, (int, float)) and lo <= float(value) <= hi):
            raise ValidationError(f"robowheel_grasp.{name}", f"a number in [{lo}, {hi}]", repr(value))
    if approach not in ("human", "surface"):
        raise ValidationError("robowheel_grasp.site_approach", "'human' or 'surface'", repr(approach))
    obj = demo.object(object_name)
    if obj is None:
        raise ValidationError("grasp_site.object", f"an object of the demo ({[o.name for o in demo.objects]})", repr(object_name))
    if obj.mesh is None:
        raise ValidationError(f"grasp_site: object {object_name!r}.mesh", "a mesh (the site is chosen on it)", "None")
    import trimesh

    mesh = obj.load_mesh()
    surface = _surface(mesh)
    hand = demo.hand(side)
    ok_hand = usable(hand)
    n = len(poses)
    fps = (n - 1) / (demo.timestamps[-1] - demo.timestamps[0]) if n > 1 else 30.0
    ok = np.isfinite(poses).all(axis=(1, 2)) & np.asarray(obj.valid, bool)
    opts = {"site_contact": contact, "site_patch": patch, "site_depth": depth, "site_standoff": standoff,
            "site_approach_s": approach_s, "site_blend_s": blend_s, "site_close_lead": close_lead,
            "site_approach": approach}  # fmt: skip
    out = poses.copy()
    closed = np.asarray(closure, float).copy()
    done: list[GraspSite] = []
    for i, seg in enumerate(segments):
        if seg.label != "hold" or seg.object not in (None, object_name):
            continue
        frames = [k for k in range(seg.start, min(seg.end, n)) if ok[k] and ok_hand[k]]
        if not frames:
            done.append(GraspSite(i, None, 0, reason="no frame with a gripper pose, the hand and the object", options=opts))
            continue
        inv = np.linalg.inv(obj.poses[frames])
        kp = np.einsum("fij,fkj->fki", inv[:, :3, :3], hand.keypoints[frames]) + inv[:, None, :3, 3]
        kp = kp.reshape(-1, 3)
        _, dist, _ = trimesh.proximity.closest_point(mesh, kp)
        touching = kp[np.asarray(dist) < contact]
        if len(touching) == 0:
            done.append(GraspSite(i, None, 0, reason=f"no hand keypoint within {contact} m of the mesh", options=opts))
            continue
        c = touching.mean(axis=0)
        k0 = frames[0]
        human = np.linalg.solve(obj.poses[k0], poses[k0])  # the human's gripper pose in the object frame
        d, _, centre = local_chord(surface, c, patch)
        d = d if d @ human[:3, 1] >= 0 else -d
        a = human[:3, 2] - (human[:3, 2] @ d) * d
        if np.linalg.norm(a) < 0.2:
            done.append(GraspSite(i, None, len(touching), reason="the human's approach axis is within 12 deg of the "
                                  "object's thin direction (no approach across it)", options=opts))  # fmt: skip
            continue
        a /= np.linalg.norm(a)
        if approach == "surface":
            a = _surface_approach(mesh, centre, a, d)
        entry = surface_entry(mesh, centre, a)
        _, w, centre = local_chord(surface, entry + depth * a, patch, d)
        site = np.eye(4)
        site[:3, 0], site[:3, 1], site[:3, 2], site[:3, 3] = np.cross(d, a), d, a, centre
        _, human_w, _ = local_chord(surface, centre, patch, human[:3, 1] / np.linalg.norm(human[:3, 1]))
        _, tcp_d, _ = trimesh.proximity.closest_point(mesh, human[None, :3, 3])
        kc = seg.start
        while kc > 0 and closure[kc - 1] > 0.0 and ok[kc - 1]:
            kc -= 1  # the frame the closing starts
        lead = min(round(close_lead * fps), kc)  # close this many frames earlier (the object is still at rest)
        if lead > 0:
            ramp = closed[kc : seg.start + 1].copy()
            closed[kc - lead : kc - lead + len(ramp)] = ramp
            closed[kc - lead + len(ramp) : seg.start + 1] = np.maximum(closed[kc - lead + len(ramp) : seg.start + 1], 1.0)
            kc -= lead
        ke = min(seg.end, n - 1)
        while ke < n - 1 and closure[ke] > 0.0 and ok[ke + 1]:
            ke += 1  # the frame the fingers are open again
        held = np.arange(kc, ke + 1)
        out[held] = obj.poses[held] @ site
        _approach_path(out, poses, obj.poses[kc] @ site, kc, -1, fps, standoff, approach_s, blend_s, ok)
        _approach_path(out, poses, obj.poses[ke] @ site, ke, 1, fps, standoff, approach_s, blend_s, ok)
        done.append(GraspSite(i, site, len(touching), w, human_w, _first(tcp_d), kc, ke, "", opts))
    return out, closed, done


def _surface_approach(mesh: object, point: NDArray[np.float64], a: NDArray[np.float64], d: NDArray[np.float64]
                      ) -> NDArray[np.float64]:  # fmt: skip
    """The inward normal of the face where the line through ``point`` along ``a`` enters the mesh, made perpendicular
    to the closing axis ``d``; ``a`` itself where no face lies behind ``point`` or that normal is within 30 deg of
    ``d``."""
    hits, _, tri = mesh.ray.intersects_location((point - a)[None], a[None], multiple_hits=True)  # type: ignore[attr-defined]
    s = (np.asarray(hits, float).reshape(-1, 3) - point) @ a
    behind = np.flatnonzero(s < 0.0)
    if len(behind) == 0:
        return a
    normal = np.asarray(mesh.face_normals, float)[tri[behind[np.argmax(s[behind])]]]  # type: ignore[attr-defined]
    inward = -normal if normal @ a < 0 else normal  # pointing along the approach, into the object
    inward = inward - (inward @ d) * d
    norm = float(np.linalg.norm(inward))
    return inward / norm if norm > 0.5 else a


def surface_entry(mesh: object, point: NDArray[np.float64], a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Where the line through ``point`` along the unit ``a`` last enters the mesh before ``point`` (the surface a
    gripper coming in along ``a`` meets first near ``point``); ``point`` itself when no face lies behind it."""
    origin = point - 1.0 * a
    hits, _, _ = mesh.ray.intersects_location(origin[None], a[None], multiple_hits=True)  # type: ignore[attr-defined]
    hits = np.asarray(hits, float).reshape(-1, 3)
    s = (hits - point) @ a
    behind = hits[s < 0.0]
    if len(behind) == 0:
        return point
    return behind[int(np.argmax((behind - point) @ a))]


def _first(d: object) -> float:
    """First element of a closest-point distance array as a float (NaN when empty)."""
    arr = np.asarray(d, float).ravel()
    return float(arr[0]) if len(arr) else float("nan")
