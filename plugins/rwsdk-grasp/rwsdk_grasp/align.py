"""Closing-axis alignment: turn the gripper so that it closes across the object's narrowest width.

A human closes the hand on a box at whatever angle the wrist happens to have; a parallel gripper
closing across a box's diagonal, or with its closing axis tilted against the box faces, squeezes the
box until it turns face-on to the fingers, and the box slides in the fingers while it turns (on the
generated demos the human's closing axis is 20-45 deg off the box faces in half the grasps). Grasp
planners for parallel grippers close along a direction where the object's width has a local minimum
(a box's face normals, not its diagonals). This module does the same for a retargeted grasp:

- at the first frame of each ``hold`` segment, the object's width (its mesh vertices' extent along a
  direction) is measured over 2000 directions of a half sphere, about 3 deg apart, in the object frame;
- each local minimum of the sampled widths is refined by Nelder-Mead; the one nearest the gripper's
  closing axis (y, either sign) is the closing direction; none when the width varies by less than
  ``min_contrast`` (a sphere) or that minimum is more than ``max_angle`` away;
- the gripper turns through the TCP (its position is unchanged) by the smallest rotation taking its
  closing axis onto that direction, held fixed in the gripper frame for the whole segment (the object
  moves with the hand, so the gripper's pose relative to the object stays fixed as the human's was),
  complete from the last frame before the segment where the TCP is still (object radius + 4 cm) away from
  the object to the first frame after it where it is again (turning near the object would sweep the
  fingers through it), ramped in over ``ramp`` seconds before and out over ``ramp`` seconds after.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from rwsdk.core import HOIDemo, Segment
from rwsdk.errors import ValidationError

CLEARANCE = 0.04  # [m] the turn is complete before the TCP comes within (object radius + this) of the object
MINIMUM_RADIUS = np.deg2rad(8.0)  # [rad] a local width minimum is the narrowest direction within this angle


@dataclass(frozen=True)
class Alignment:
    """What :func:`align_closing` did for one hold segment.

    Attributes:
        segment: index of the hold segment among the segments given.
        frame: first frame of the segment (where the width was measured).
        angle: [rad] of the turn applied (0 when none was).
        width_before, width_after: [m] object width along the closing axis before and after.
        reason: why no turn was applied ("" when one was).
    """

    segment: int
    frame: int
    angle: float
    width_before: float
    width_after: float
    reason: str = ""

    def as_dict(self) -> dict[str, float | int | str]:
        return {
            "segment": self.segment, "frame": self.frame, "angle_deg": float(np.degrees(self.angle)),
            "width_before_m": self.width_before, "width_after_m": self.width_after, "reason": self.reason,
        }  # fmt: skip


def _names(demo: HOIDemo) -> list[str]:
    return [o.name for o in demo.objects]


def sphere_directions(n: int = 4000) -> NDArray[np.float64]:
    """(~n/2, 3) unit directions of the upper half of a Fibonacci sphere (width is the same for d and -d)."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    r = np.sqrt(1.0 - z * z)
    phi = k * np.pi * (3.0 - np.sqrt(5.0))
    d = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
    return d[d[:, 2] >= 0.0]


def width(vertices: NDArray[np.float64], dirs: NDArray[np.float64]) -> NDArray[np.float64]:
    """Width [m] of ``vertices`` (V, 3) along each unit direction of ``dirs`` (K, 3)."""
    proj = vertices @ dirs.T
    return proj.max(axis=0) - proj.min(axis=0)


@functools.lru_cache(maxsize=1)
def _neighbours() -> NDArray[np.bool_]:
    """(K, K) whether two directions of :data:`_DIRS` are within :data:`MINIMUM_RADIUS` (either sign)."""
    near = np.abs(_DIRS @ _DIRS.T) >= np.cos(MINIMUM_RADIUS)
    np.fill_diagonal(near, False)
    return near


def _local_minima(w: NDArray[np.float64]) -> NDArray[np.int64]:
    """Indices of directions of :data:`_DIRS` whose width ``w`` is <= that of every neighbour."""
    wn = np.where(_neighbours(), w[None, :], np.inf)
    return np.flatnonzero(w <= wn.min(axis=1))


def _refine(vertices: NDArray[np.float64], d0: NDArray[np.float64]) -> NDArray[np.float64]:
    """The direction near ``d0`` (unit) of locally minimal width (Nelder-Mead on a tangent-plane chart)."""
    from scipy.optimize import minimize

    u = np.cross(d0, [1.0, 0.0, 0.0] if abs(d0[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(d0, u)

    def at(x: NDArray[np.float64]) -> NDArray[np.float64]:
        d = d0 + x[0] * u + x[1] * v
        return d / np.linalg.norm(d)

    res = minimize(lambda x: float(width(vertices, at(x)[None])[0]), np.zeros(2), method="Nelder-Mead",
                   options={"xatol": 1e-4, "fatol": 1e-7, "initial_simplex": [[0, 0], [0.03, 0], [0, 0.03]]})  # fmt: skip
    return at(res.x)


def closing_direction(
    vertices: NDArray[np.float64], closing: NDArray[np.float64], min_contrast: float, max_angle: float
) -> tuple[NDArray[np.float64] | None, str]:
    """The unit direction (object frame, sign nearest ``closing``) of the local width minimum nearest the unit
    ``closing`` axis, and ""; or None and the reason there is none."""
    dirs = _DIRS
    w = width(vertices, dirs)
    if w.max() - w.min() < min_contrast * w.max():
        return None, f"width varies by less than {min_contrast:.0%} over all directions"
    minima = _local_minima(w)
    if len(minima) == 0:
        return None, "no local minimum of the width"
    # a sampled minimum can sit on a slope between samples: refine each, then take the one nearest the closing axis
    refined = [_refine(vertices, dirs[i]) for i in minima]
    d = max(refined, key=lambda r: abs(float(r @ closing)))
    d = d if d @ closing >= 0 else -d
    ang = float(np.arccos(np.clip(d @ closing, -1.0, 1.0)))
    if ang > max_angle:
        return None, f"nearest narrow direction is {np.degrees(ang):.0f} deg away (> max_angle)"
    return d, ""


_DIRS = sphere_directions()


def _weights(n: int, start: int, end: int, ramp_frames: int) -> NDArray[np.float64]:
    """(n,) 1 on frames [start, end), smoothstep ramps of ``ramp_frames`` frames before and after, else 0."""
    w = np.zeros(n)
    w[start:end] = 1.0
    for k in range(1, ramp_frames + 1):
        s = 1.0 - k / (ramp_frames + 1)
        s = s * s * (3.0 - 2.0 * s)
        if start - k >= 0:
            w[start - k] = max(w[start - k], s)
        if end - 1 + k < n:
            w[end - 1 + k] = max(w[end - 1 + k], s)
    return w


def _clear_span(
    poses: NDArray[np.float64], obj: NDArray[np.float64], ok: NDArray[np.bool_], seg: Segment, clear: float
) -> tuple[int, int]:  # fmt: skip
    """Frames [a, b) around ``seg``: from the last frame before it where the TCP is still ``clear`` [m] from the
    object to the first frame after it where it is again (the turn is complete while the fingers are near)."""
    dist = np.linalg.norm(poses[:, :3, 3] - obj[:, :3, 3], axis=1)
    far = ok & (dist >= clear)
    before = np.flatnonzero(far[: seg.start])
    after = np.flatnonzero(far[seg.end :])
    a = int(before[-1]) + 1 if len(before) else 0
    b = seg.end + int(after[0]) if len(after) else len(poses)
    return a, b


def align_closing(
    demo: HOIDemo, poses: NDArray[np.float64], segments: tuple[Segment, ...], object_name: str,
    *, ramp: float = 0.5, max_angle: float = np.deg2rad(75.0), min_contrast: float = 0.03,
) -> tuple[NDArray[np.float64], list[Alignment]]:  # fmt: skip
    """Gripper poses ``poses`` (T, 4, 4) (z approach, y closing) turned to close across the object's narrow width in
    every ``hold`` segment of ``segments`` (see the module doc); returns the new poses and what was done.

    Raises:
        ValidationError: the object is not in the demo, has no mesh, or an option is out of range.
    """
    if not 0.0 <= ramp <= 5.0:
        raise ValidationError("align_closing.ramp", "0..5 s", repr(ramp))
    if not 0.0 < max_angle <= np.pi / 2:
        raise ValidationError("align_closing.max_angle", "0 < max_angle <= pi/2 rad", repr(max_angle))
    if not 0.0 <= min_contrast < 1.0:
        raise ValidationError("align_closing.min_contrast", "0 <= min_contrast < 1", repr(min_contrast))
    obj = demo.object(object_name)
    if obj is None:
        raise ValidationError("align_closing.object", f"an object of the demo ({_names(demo)})", repr(object_name))
    verts = np.asarray(obj.load_mesh().convex_hull.vertices, float)  # widths depend on the hull only
    n = len(poses)
    fps = (n - 1) / (demo.timestamps[-1] - demo.timestamps[0]) if n > 1 else 30.0
    ramp_frames = round(ramp * fps)
    clear = float(np.linalg.norm(verts, axis=1).max()) + CLEARANCE
    ok = np.isfinite(poses).all(axis=(1, 2)) & obj.valid
    rotvec = np.zeros((n, 3))  # gripper-frame turn per frame
    done: list[Alignment] = []
    holds = [(i, s) for i, s in enumerate(segments) if s.label == "hold" and s.object in (None, object_name)]
    for i, seg in holds:
        frames = [k for k in range(seg.start, seg.end) if np.isfinite(poses[k]).all() and obj.valid[k]]
        if not frames:
            why = "no frame with both a gripper and an object pose"
            done.append(Alignment(i, seg.start, 0.0, float("nan"), float("nan"), why))
            continue
        k = frames[0]
        R_obj, R_g = obj.poses[k, :3, :3], poses[k, :3, :3]
        closing = R_obj.T @ R_g[:, 1]
        before = float(width(verts, closing[None])[0])
        d, reason = closing_direction(verts, closing, min_contrast, max_angle)
        if d is None:
            done.append(Alignment(i, k, 0.0, before, before, reason))
            continue
        axis = np.cross(closing, d)
        ang = float(np.arctan2(np.linalg.norm(axis), closing @ d))
        done.append(Alignment(i, k, ang, before, float(width(verts, d[None])[0]), ""))
        if ang < 1e-6:
            continue
        turn = R_g.T @ (R_obj @ (axis / np.linalg.norm(axis))) * ang  # rotation vector in the gripper frame
        wts = _weights(n, *_clear_span(poses, obj.poses, ok, seg, clear), ramp_frames)
        rotvec = np.where((wts > 0)[:, None], wts[:, None] * turn, rotvec)
    out = poses.copy()
    turned = np.flatnonzero(np.linalg.norm(rotvec, axis=1) > 0.0)
    if len(turned):
        out[turned, :3, :3] = poses[turned, :3, :3] @ Rotation.from_rotvec(rotvec[turned]).as_matrix()
    return out, done


def _side_offset(
    poses: NDArray[np.float64], obj: NDArray[np.float64], grasp_in_obj: NDArray[np.float64], frames: list[int], near: float
) -> float:  # fmt: skip
    """[m] largest distance of the TCP from the approach line through the grasp over ``frames`` where it is within
    ``near`` of the grasp (0 when it never is)."""
    worst = 0.0
    for k in frames:
        g = obj[k] @ grasp_in_obj
        r = poses[k, :3, 3] - g[:3, 3]
        if np.linalg.norm(r) > near:
            continue
        worst = max(worst, float(np.linalg.norm(r - (r @ g[:3, 2]) * g[:3, 2])))
    return worst


def approach_straight(
    demo: HOIDemo, poses: NDArray[np.float64], closure: NDArray[np.float64], segments: tuple[Segment, ...],
    object_name: str, *, standoff: float = 0.08, window: float = 1.2, lateral: float = 0.015,
) -> tuple[NDArray[np.float64], list[dict[str, float | int]]]:  # fmt: skip
    """Gripper poses ``poses`` (T, 4, 4) that reach each grasp through a pre-grasp point and a straight approach
    where the estimated path comes in sideways (more than ``lateral`` [m] off the approach line within
    ``standoff`` of the grasp).

    A human hand may swing onto an object sideways with the fingers spread wide (the generated pinch demos come
    in level with the box from 8 cm to the side); a parallel gripper following that path sweeps a finger
    through the object and pushes it away before it closes. Grasp planners go to a pre-grasp pose
    ``standoff`` [m] back along the approach axis and come in along it. For each ``hold`` segment of
    ``object_name``, with the grasp pose = the gripper pose at the frame the fingers start closing (carried with
    the object): over the frames before that one where the estimated TCP is within ``reach`` [m] of the grasp
    (at most ``window`` [s]) the TCP blends (smoothstep) from the estimated path
    to the pre-grasp point during the first half and moves along the approach axis from there onto the grasp
    during the second; after the fingers have opened again it leaves the same way, mirrored. Orientation is
    unchanged. Returns the poses and per segment the grasp and release frames and the largest shift [m].
    """
    obj = demo.object(object_name)
    if obj is None:
        raise ValidationError("approach_straight.object", f"an object of the demo ({_names(demo)})", repr(object_name))
    n = len(poses)
    fps = (n - 1) / (demo.timestamps[-1] - demo.timestamps[0]) if n > 1 else 30.0
    span = max(2, round(window * fps))
    ok = np.isfinite(poses).all(axis=(1, 2)) & np.asarray(obj.valid, bool)
    out = poses.copy()
    done: list[dict[str, float | int]] = []
    for i, seg in enumerate(segments):
        if seg.label != "hold" or seg.object not in (None, object_name) or not ok[min(seg.start, n - 1)]:
            continue
        kc = seg.start
        while kc > 0 and closure[kc - 1] > 0.0 and ok[kc - 1]:
            kc -= 1  # the frame the closing starts
        ke = min(seg.end, n - 1)
        while ke < n - 1 and closure[ke] > 0.0:
            ke += 1  # the frame the fingers are open again
        shift = 0.0
        for anchor, step in ((kc, -1), (ke, 1)):
            if not ok[anchor]:
                continue
            grasp_in_obj = np.linalg.solve(obj.poses[anchor], poses[anchor])  # the grasp rides with the object
            frames = []  # nearest the grasp first
            k = anchor + step
            while 0 <= k < n and ok[k] and len(frames) < span and closure[k] == 0.0:
                frames.append(k)
                k += step
            if _side_offset(poses, obj.poses, grasp_in_obj, frames, standoff) <= lateral:
                continue  # the estimated path already comes in (leaves) along the approach axis
            m = len(frames)
            half = m // 2
            for j, k in enumerate(frames):
                g = obj.poses[k] @ grasp_in_obj
                a = g[:3, 2]
                pre = g[:3, 3] - standoff * a
                if j < half:  # straight along the approach axis between the pre-grasp point and the grasp
                    new = g[:3, 3] - standoff * ((j + 1) / half) * a
                else:  # blend between the estimated path (far end) and the pre-grasp point
                    u = (m - j) / (m - half + 1)  # 1 next to the straight part, towards 0 at the window's end
                    w = u * u * (3.0 - 2.0 * u)
                    new = (1 - w) * poses[k, :3, 3] + w * pre
                shift = max(shift, float(np.linalg.norm(new - poses[k, :3, 3])))
                out[k, :3, 3] = new
        done.append({"segment": i, "grasp_frame": kc, "release_frame": ke, "shift_max_m": shift})
    return out, done
