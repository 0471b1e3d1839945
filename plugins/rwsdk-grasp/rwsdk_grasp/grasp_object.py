"""``grasp_state_object``: the hand holds an object when the object moves with the hand.

Per frame t, between the usable frames (hand and object valid) w before and w after it:

- object speed v(t) = |p_o(b) - p_o(a)| / (t_b - t_a) [m/s];
- follow error e(t) = |r(b) - r(a)|, where r = H^-1 p_o is the object's position in the
  hand frame H (the wrist pose when the track has one, else the whole-hand palm frame from the
  keypoints); if the object moves with the hand, r stays constant and e is ~0 while v is large;
- near: the object is within ``near_radius`` of the palm centre.

Entry (strict): v > ``speed_on`` and e < ``follow_ratio`` x displacement + ``follow_tol`` and near.
Stay (loose): v > ``speed_off`` with the same follow and near tests. The state is True on every
maximal stay-run that contains an entry frame (two-level hysteresis), then holds shorter than
``min_hold`` [s] are dropped and open gaps shorter than ``min_gap`` [s] are filled. Finally a hold
in which the object travels less than ``min_travel`` (0.02 m) from where it was picked up is
dropped: on the real HOT3D excerpt, headset jitter moves a coffee pot and the hand next to it by
the same ~1 cm (common-mode noise of world poses computed through the headset), which passes
the follow test but is not a carry.

Growing over contact (objects with a mesh): the rigid-follow test fails while a grasp forms and while
it ends, although the hand is what moves the object: the closing fingers drag and tip it before the
lift, and it slides and settles on the table before the fingers leave it (the real TACO take: the
roller moves 1-1.3 cm per 2 frames in the hand frame over the 6 frames before the lift). So each hold
grows over the neighbouring frames where the object moves faster than ``speed_on`` (the strict level:
these frames lack the follow evidence) while a hand keypoint is within ``contact_radius`` (0.01 m) of
its mesh surface (:mod:`rwsdk_grasp.contact`); such runs closer than ``min_gap`` to a hold join it.
An object without a mesh keeps the rigid-follow hold (contact cannot be measured).

An object at rest in the hand cannot be told from an object at rest on the table by motion alone:
the hold starts when the object starts moving with the hand and ends when it stops (for a
minimum-jerk carry this is within ~2-3 frames of the true grasp and release, see the tests).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import invert_pose, make_pose, transform_points
from rwsdk.core import HOIDemo, ObjectTrack
from rwsdk.errors import ValidationError
from rwsdk_grasp._inputs import check_options, hand_of, nearest_object, usable
from rwsdk_grasp.contact import keypoint_surface_distance
from rwsdk_grasp.features import palm_centre
from rwsdk_grasp.frames import orthonormalize, whole_hand_axes
from rwsdk_grasp.state import GraspState, finish, seconds_to_frames
from rwsdk_grasp.temporal import clean_runs, runs, two_level_hysteresis

OPTIONS = (
    "side",
    "object",
    "window",
    "speed_on",
    "speed_off",
    "follow_ratio",
    "follow_tol",
    "near_radius",
    "min_hold",
    "min_gap",
    "ramp_frames",
    "min_travel",
    "contact_radius",
)


def hand_frames(demo: HOIDemo, side: str) -> NDArray[np.float64]:
    """(T, 4, 4) hand reference poses: the wrist pose if tracked, else the palm frame; NaN where unusable."""
    hand = demo.hand(side)
    ok = usable(hand)
    if hand.wrist_pose is not None:
        return np.where(ok[:, None, None], hand.wrist_pose, np.nan)
    kp = np.where(ok[:, None, None], hand.keypoints, np.nan)
    R, o = whole_hand_axes(kp, side)
    return make_pose(orthonormalize(R), o)


def _window_pairs(ok: NDArray[np.bool_], w: int) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
    """For each frame t, the usable frames (a, b) ``w`` usable frames before and after it (clipped at
    the ends), and whether the pair exists (t usable, a < b); unusable frames are skipped, not filled."""
    n = len(ok)
    idx = np.flatnonzero(ok)
    a, b = np.zeros(n, np.int64), np.zeros(n, np.int64)
    pair = np.zeros(n, bool)
    if len(idx) >= 2:
        pos = np.searchsorted(idx, np.arange(n))
        a = idx[np.clip(pos - w, 0, len(idx) - 1)]
        b = idx[np.clip(pos + w, 0, len(idx) - 1)]
        pair = ok & (b > a)
    return a, b, pair


def _grow_over_contact(
    closed: NDArray[np.bool_],
    fast: NDArray[np.bool_],
    obj: ObjectTrack,
    keypoints: NDArray[np.float64],
    radius: float,
    min_gap: int,
) -> NDArray[np.bool_]:
    """Holds (T,) grown over the adjacent ``fast`` frames (object faster than ``speed_on``) on which a hand
    keypoint (T, 21, 3) [m] is within ``radius`` [m] of the object's mesh; runs within ``min_gap`` frames join."""
    frames = np.flatnonzero(fast & ~closed)
    touching = np.zeros(len(closed), bool)
    touching[frames] = keypoint_surface_distance(obj, keypoints, frames) < radius
    return two_level_hysteresis(closed, clean_runs(closed | touching, 0, min_gap))


class GraspStateObject:
    """Entry point ``grasp_state_object``: ``estimate(demo, side="right", **options) -> GraspState``.

    Options (defaults): ``object`` name (the nearest object within ``near_radius``), ``window``
    frames (1), ``speed_on`` 0.03 m/s, ``speed_off`` 0.01 m/s, ``follow_ratio`` 0.3,
    ``follow_tol`` 0.001 m, ``near_radius`` 0.15 m, ``min_hold`` 0.2 s, ``min_gap`` 0.2 s,
    ``ramp_frames`` 3, ``min_travel`` 0.02 m, ``contact_radius`` 0.01 m.
    """

    name = "grasp_state_object"
    capabilities = frozenset({"demo_input"})  # estimate(demo): rwsdk.plugins.protocols.Estimator

    def estimate(self, demo: HOIDemo, side: str = "right", **options: Any) -> GraspState:
        check_options(self.name, options, OPTIONS)
        hand = hand_of(demo, side, self.name)
        H = hand_frames(demo, side)
        centre = palm_centre(np.where(usable(hand)[:, None, None], hand.keypoints, np.nan))
        near_radius = float(options.get("near_radius", 0.15))
        obj = self._object(demo, options.get("object"), centre, near_radius)
        radius = float(options.get("contact_radius", 0.01))
        if not (np.isfinite(radius) and radius >= 0):
            raise ValidationError("grasp_state_object.contact_radius", "a distance >= 0 m", repr(radius))
        w = int(options.get("window", 1))
        if w < 1:
            raise ValidationError("grasp_state_object.window", "an integer >= 1", repr(w))
        ok = usable(hand) & obj.valid & np.isfinite(H).all(axis=(1, 2))
        a, b, pair = _window_pairs(ok, w)
        p = obj.positions
        r = transform_points(invert_pose(np.where(ok[:, None, None], H, np.eye(4))), p)
        disp = np.linalg.norm(p[b] - p[a], axis=1)
        dt = demo.timestamps[b] - demo.timestamps[a]
        with np.errstate(invalid="ignore", divide="ignore"):
            speed = np.where(pair, disp / np.where(dt > 0, dt, 1.0), np.nan)
        follow_err = np.linalg.norm(r[b] - r[a], axis=1)
        follows = follow_err < float(options.get("follow_ratio", 0.3)) * disp + float(options.get("follow_tol", 0.001))
        near = np.linalg.norm(p - centre, axis=1) < near_radius
        base = pair & follows & near
        on = base & (speed > float(options.get("speed_on", 0.03)))
        stay = base & (speed > float(options.get("speed_off", 0.01)))
        timing = (float(options.get("min_hold", 0.2)), float(options.get("min_gap", 0.2)), int(options.get("ramp_frames", 3)))
        fps = demo.fps if demo.fps > 0 else 30.0
        closed = clean_runs(
            two_level_hysteresis(on, stay),
            seconds_to_frames("min_hold", timing[0], fps),
            seconds_to_frames("min_gap", timing[1], fps),
        )
        min_travel = float(options.get("min_travel", 0.02))
        for start, end in runs(closed):
            seg = p[start:end][ok[start:end]]
            if len(seg) == 0 or np.linalg.norm(seg - seg[0], axis=1).max() < min_travel:
                closed[start:end] = False  # common-mode jitter of hand and object is not a carry
        if obj.mesh is not None and radius > 0 and closed.any():
            fast = pair & (np.nan_to_num(speed) > float(options.get("speed_on", 0.03)))
            closed = _grow_over_contact(closed, fast, obj, hand.keypoints, radius, seconds_to_frames("min_gap", timing[1], fps))
        return finish(closed, demo.fps, *timing, side, obj.name, "object", speed)

    @staticmethod
    def _object(demo: HOIDemo, name: str | None, centre: NDArray[np.float64], radius: float) -> ObjectTrack:
        if name is not None:
            return demo.object(name)
        ok = np.isfinite(centre).all(axis=1)
        obj = nearest_object(demo, centre, ok, radius)
        if obj is None:
            raise ValidationError(
                "grasp_state_object.object",
                f"an object track within {radius} m of the hand",
                f"objects {[o.name for o in demo.objects]} (none near)",
            )
        return obj
