"""Camera -> world -> canonical action space A (RoboWheel appendix).

``canonicalize(demo)`` returns the demo expressed in A together with the :class:`CanonicalFrame`
that did it; ``decanonicalize`` undoes it (to float rounding, ~1e-15 m).

Construction of A from a world-frame demo (world z is up by convention; readers convert):

1. z = world up.
2. With an object and a hand: the dominant (hand, object) pair is the one that comes closest.
   The first salient frame is the first frame where that hand's wrist comes within
   ``contact_radius`` of the object, or where the object starts to move, whichever is first; if
   neither happens, the frame of closest approach. y is the mean, over the approach phase (the
   ``approach_window`` seconds before the salient frame), of the unit hand->object vectors
   projected on the horizontal plane. Origin: the object's position at the salient frame.
3. With a body (hips and shoulders named, see :mod:`rwsdk.body_joints`): x is the lateral left->right vector from hips and
   shoulders, projected on the horizontal plane and averaged over the sequence; y = z x x
   (forward). Origin: the object at the salient frame if there is one, else the pelvis at the
   first frame, projected onto the lowest joint height (the floor).
4. Fallbacks, recorded in ``CanonicalFrame.method``: a vertical approach (horizontal component
   below ``min_horizontal``) or a hand without object uses the hand's mean horizontal motion
   (``hand_motion``); if that is degenerate too, the world's horizontal +y (``world_heading``).
5. A demo with no valid hand, object or body frame raises :class:`CanonicalFrameError`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rwsdk.body_joints import find_joints
from rwsdk.conventions import UP_AXIS, WRIST, invert_pose, make_pose
from rwsdk.core.demo import HOIDemo
from rwsdk.core.frame import CanonicalFrame, transform_demo
from rwsdk.core.validation import filled
from rwsdk.errors import CanonicalFrameError, FrameMismatchError, ValidationError

_FRAME_JOINTS = ("left_hip", "right_hip", "left_shoulder", "right_shoulder")  # by name: rwsdk.body_joints


def lift_to_world(demo: HOIDemo, T_world_camera: NDArray[np.float64] | None = None) -> HOIDemo:
    """Express a camera-frame demo in the world frame.

    Args:
        demo: a demo with ``frame == "camera"`` (a world demo is returned unchanged).
        T_world_camera: (4, 4) or (T, 4, 4) camera-to-world poses; defaults to
            ``demo.camera.T_world_camera``.
    """
    if demo.frame == "world":
        return demo
    if demo.frame != "camera":
        raise FrameMismatchError("camera", demo.frame, "lift_to_world")
    T = T_world_camera if T_world_camera is not None else (demo.camera.T_world_camera if demo.camera else None)
    if T is None:
        raise CanonicalFrameError(
            "the demo is in the camera frame and no camera-to-world transform is known; pass T_world_camera"
        )
    T = np.asarray(T, dtype=float)
    if T.ndim == 3 and len(T) != demo.num_frames:
        raise ValidationError("T_world_camera", f"(4, 4) or ({demo.num_frames}, 4, 4)", f"shape {T.shape}")
    lifted = transform_demo(demo, T, "world", None)
    # the camera track keeps its camera-to-world poses (transform_demo composed them with T)
    if demo.camera is not None:
        from rwsdk.core.demo import Camera

        lifted = lifted.replace(camera=Camera(demo.camera.intrinsics, T, demo.camera.width, demo.camera.height))
    return lifted


def _horizontal(v: NDArray[np.float64]) -> NDArray[np.float64]:
    return v - np.outer(v @ UP_AXIS, UP_AXIS) if v.ndim == 2 else v - (v @ UP_AXIS) * UP_AXIS


def _frame_from_y(y: NDArray[np.float64], origin: NDArray[np.float64]) -> NDArray[np.float64]:
    """T_canonical_world for unit horizontal y, z up, x = y x z, origin (world)."""
    z = UP_AXIS
    x = np.cross(y, z)
    R_world_canonical = np.stack([x, y, z], axis=1)
    return invert_pose(make_pose(R_world_canonical, origin))


def _salient(demo: HOIDemo, contact_radius: float, motion_threshold: float):
    """(hand, object, salient frame, hand->object distances) of the closest pair, or None."""
    best = None
    for h in demo.hands:
        for o in demo.objects:
            ok = filled(h.valid, "HandTrack.valid") & filled(o.valid, "ObjectTrack.valid")
            if not ok.any():
                continue
            d = np.where(ok, np.linalg.norm(h.keypoints[:, WRIST] - o.positions, axis=1), np.inf)
            if best is None or d.min() < best[3].min():
                best = (h, o, ok, d)
    if best is None:
        return None
    h, o, ok, d = best
    near = np.flatnonzero(d < contact_radius)
    first_valid = int(np.flatnonzero(filled(o.valid, "ObjectTrack.valid"))[0])
    moved = np.flatnonzero(
        filled(o.valid, "ObjectTrack.valid") & (np.linalg.norm(o.positions - o.positions[first_valid], axis=1) > motion_threshold)
    )
    candidates = [int(near[0])] if len(near) else []
    candidates += [int(moved[0])] if len(moved) else []
    salient = min(candidates) if candidates else int(np.argmin(d))
    return h, o, salient, d


def build_canonical_frame(
    demo: HOIDemo,
    *,
    contact_radius: float = 0.08,
    motion_threshold: float = 0.02,
    approach_window: float = 1.0,
    min_horizontal: float = 0.2,
) -> CanonicalFrame:
    """Build A for a world-frame demo (see the module docstring for the construction).

    Args:
        contact_radius: [m] wrist-object distance that counts as reaching the object.
        motion_threshold: [m] object displacement that counts as the object starting to move.
        approach_window: [s] length of the approach phase before the salient frame.
        min_horizontal: minimum norm of the mean horizontal unit approach vector; below it the
            approach counts as vertical and a fallback applies.
    """
    if demo.frame != "world":
        raise FrameMismatchError("world", demo.frame, "build_canonical_frame")
    sal = _salient(demo, contact_radius, motion_threshold)
    if demo.body is not None:
        b = demo.body
        found = find_joints(b.joint_names, _FRAME_JOINTS)
        idx = None if found is None else [found[j] for j in _FRAME_JOINTS]
        if idx is not None and filled(b.valid, "BodyTrack.valid").any():
            P = b.positions[filled(b.valid, "BodyTrack.valid")]
            lateral = (P[:, idx[1]] - P[:, idx[0]]) + (P[:, idx[3]] - P[:, idx[2]])
            x = _horizontal(lateral).mean(axis=0)
            if np.linalg.norm(x) > 1e-6:
                x = x / np.linalg.norm(x)
                y = np.cross(UP_AXIS, x)
                if sal is not None:
                    origin, frame0, hand, obj = sal[1].positions[sal[2]], sal[2], sal[0].side, sal[1].name
                else:
                    f0 = int(np.flatnonzero(filled(b.valid, "BodyTrack.valid"))[0])
                    pelvis = 0.5 * (b.positions[f0, idx[0]] + b.positions[f0, idx[1]])
                    floor = b.positions[f0, :, 2].min()
                    origin, frame0, hand, obj = np.array([pelvis[0], pelvis[1], floor]), f0, None, None
                return CanonicalFrame(_frame_from_y(y, origin), "body", frame0, hand, obj, y)
    if sal is not None:
        h, o, s, _ = sal
        t = demo.timestamps
        phase = np.flatnonzero(
            (t >= t[s] - approach_window)
            & (t <= t[s])
            & filled(h.valid, "HandTrack.valid")
            & filled(o.valid, "ObjectTrack.valid")
        )
        v = o.positions[phase] - h.keypoints[phase, WRIST]
        with np.errstate(invalid="ignore"):
            u = _horizontal(v / np.linalg.norm(v, axis=1, keepdims=True))
        mean = np.nanmean(u, axis=0) if len(u) else np.zeros(3)
        origin = o.positions[s]
        if np.linalg.norm(mean) >= min_horizontal:
            y = mean / np.linalg.norm(mean)
            return CanonicalFrame(_frame_from_y(y, origin), "approach", s, h.side, o.name, y)
        y, method = _hand_motion_or_heading(h, min_horizontal)
        return CanonicalFrame(_frame_from_y(y, origin), method, s, h.side, o.name, y)
    hands = [h for h in demo.hands if filled(h.valid, "HandTrack.valid").any()]
    if hands:
        h = max(hands, key=lambda h: h.num_valid)
        f0 = int(np.flatnonzero(filled(h.valid, "HandTrack.valid"))[0])
        y, method = _hand_motion_or_heading(h, min_horizontal)
        return CanonicalFrame(_frame_from_y(y, h.keypoints[f0, WRIST]), method, f0, h.side, None, y)
    objects = [o for o in demo.objects if filled(o.valid, "ObjectTrack.valid").any()]
    if objects:
        o = objects[0]
        f0 = int(np.flatnonzero(filled(o.valid, "ObjectTrack.valid"))[0])
        y = np.array([0.0, 1.0, 0.0])
        return CanonicalFrame(_frame_from_y(y, o.positions[f0]), "world_heading", f0, None, o.name, y)
    if demo.body is not None and find_joints(demo.body.joint_names, _FRAME_JOINTS) is None:
        raise CanonicalFrameError(
            "cannot build the canonical frame: the body track does not name both hips and both shoulders in any "
            f"skeleton naming rwsdk knows (rwsdk.body_joints); its joints: {list(demo.body.joint_names)}"
        )
    raise CanonicalFrameError("cannot build the canonical frame: the demo has no valid hand, object or body frame")


def _hand_motion_or_heading(h, min_horizontal: float) -> tuple[NDArray[np.float64], str]:
    """Mean horizontal direction of wrist motion, or the world's +y when it is degenerate."""
    w = h.keypoints[h.valid, WRIST]
    if len(w) > 1:
        step = _horizontal(np.diff(w, axis=0))
        n = np.linalg.norm(step, axis=1)
        moving = n > 1e-4
        if moving.sum() > 0:
            mean = (step[moving] / n[moving, None]).mean(axis=0)
            if np.linalg.norm(mean) >= min_horizontal and np.linalg.norm(w[-1] - w[0]) > 0.02:
                return mean / np.linalg.norm(mean), "hand_motion"
    return np.array([0.0, 1.0, 0.0]), "world_heading"


def canonicalize(demo: HOIDemo, frame: CanonicalFrame | None = None, **options: float) -> tuple[HOIDemo, CanonicalFrame]:
    """Express ``demo`` in the canonical action space A.

    A camera-frame demo is lifted to world first (it needs known extrinsics). ``frame`` reuses a
    given :class:`CanonicalFrame`; otherwise one is built with ``options`` passed to
    :func:`build_canonical_frame`. Returns the canonical demo and the frame.
    """
    if demo.frame == "canonical":
        raise FrameMismatchError("world", "canonical", "canonicalize")
    world = lift_to_world(demo)
    cf = frame if frame is not None else build_canonical_frame(world, **options)
    out = transform_demo(world, cf.T_canonical_world, "canonical", cf.T_canonical_world)
    prov = dict(out.provenance)
    prov["canonical_frame"] = cf.to_dict()
    return out.replace(provenance=prov), cf


def decanonicalize(demo: HOIDemo) -> HOIDemo:
    """Undo :func:`canonicalize`: the same demo back in the world frame."""
    if demo.frame != "canonical" or demo.T_canonical_world is None:
        raise FrameMismatchError("canonical", demo.frame, "decanonicalize")
    out = transform_demo(demo, invert_pose(demo.T_canonical_world), "world", None)
    prov = dict(out.provenance)
    prov.pop("canonical_frame", None)
    return out.replace(provenance=prov)
