"""The ``trajectory`` augmenter (DemoGen-style): the held object moved by T_o, the holding hand adapted to it.

The hold segments are the canonical actions' (:mod:`rwsdk_augment.holds`: the grasp estimator's on a recording,
the labels on a generated demo). With ``F`` the first hold frame of the held object and ``L`` the end of its last
hold (exclusive), the holding hand's wrist positions become p~_t = p_t + o_t with the offset o_t interpolated
between anchors (the DemoGen linear remap of a free-motion segment):

- pre-grasp ``[s, F)`` (s: the first valid wrist frame): o_t = a_t d_F, a_t = (t - s) / (F - s), so the start
  is kept and the grasp moves with the object (d_F = T_o p_F - p_F, the rigid displacement at the grasp; both anchors are the
  nearest valid wrist frames inside the holds);
- hold ``[F, L)`` (and any open gap between two holds of the object, where it rests where it was put): rigid
  T_o, p~_t = T_o p_t;
- post-release ``[L, T)`` (``post_release="remap"``, the default): o_t = (1 - b_t) d_L, b_t = (t - L) / (T - 1 - L),
  d_L = T_o p_(L-1) - p_(L-1) (the displacement at the last held frame), so the hand leaves from where it let go
  (which moved with the object) and ends where the human's ended;
  ``post_release="rigid"`` keeps T_o to the end instead.

The wrist orientation turns by the same fraction of T_o's rotation R (R^a_t before, R during, R^(1 - b_t) after,
as scipy rotation vectors scaled); keypoints follow their wrist rigidly, x' = R_t (x - p_t) + p~_t. The held
object gets T_o on every frame: after release it stays where it was put down, moved by T_o. Other objects and
other hands are unchanged.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import rot_z
from rwsdk.core.demo import HOIDemo
from rwsdk.errors import ValidationError
from rwsdk_augment.check import AugmentationRejected
from rwsdk_augment.holds import Holds, find_holds

POST_RELEASE = ("remap", "rigid")


def object_transform(origin: NDArray[np.float64], dxy: NDArray[np.float64], yaw: float) -> NDArray[np.float64]:
    """T_o (4, 4): rotate by ``yaw`` [rad] about the vertical through ``origin`` (3,) [m], then shift by ``dxy`` (2,) [m]."""
    T = np.eye(4)
    R = rot_z(yaw)
    T[:3, :3] = R
    T[:3, 3] = origin - R @ origin + np.array([dxy[0], dxy[1], 0.0])
    return T


def blend_weights(n: int, first_hold: int, last_end: int | None = None, start: int = 0) -> NDArray[np.float64]:
    """(n,) fraction of T_o each frame gets: a_t on ``[start, first_hold)``, 1 on ``[first_hold, last_end)``,
    1 - b_t on ``[last_end, n)`` (module doc); 0 before ``start``. ``last_end=None``: 1 to the end."""
    w = np.zeros(n)
    e = n if last_end is None else last_end
    w[first_hold:e] = 1.0
    if first_hold > start:
        w[start:first_hold] = (np.arange(start, first_hold) - start) / (first_hold - start)
    if e < n:
        span = n - 1 - e
        w[e:] = 1.0 if span == 0 else 1.0 - (np.arange(e, n) - e) / span
    return w


def remap(p: NDArray[np.float64], T_o: NDArray[np.float64], first_hold: int, last_end: int | None = None) -> NDArray[np.float64]:
    """(T, 3) wrist positions [m] -> new positions (module doc; ``last_end=None``: rigid T_o from ``first_hold`` on).

    Raises:
        ValidationError: no valid wrist in the holds (the anchors' displacement is undefined).
    """
    n = len(p)
    e = n if last_end is None else last_end
    ok = np.isfinite(p).all(axis=1)
    inside = np.flatnonzero(ok[first_hold:e]) + first_hold
    if len(inside) == 0:
        raise ValidationError("trajectory.augment", "a valid wrist in the hold segments", f"none in [{first_hold}, {e})")
    R, t = T_o[:3, :3], T_o[:3, 3]
    out = p @ R.T + t  # rigid inside the holds
    before = np.flatnonzero(ok[:first_hold])
    w = blend_weights(n, first_hold, e, int(before[0]) if len(before) else 0)
    d_f = R @ p[inside[0]] + t - p[inside[0]]  # the rigid displacement at the grasp
    out[:first_hold] = p[:first_hold] + w[:first_hold, None] * d_f
    if e < n:
        d_l = R @ p[inside[-1]] + t - p[inside[-1]]  # ... and where the hand lets go
        out[e:] = p[e:] + w[e:, None] * d_l
    return out


def _rotations(R: NDArray[np.float64], w: NDArray[np.float64]) -> NDArray[np.float64]:
    """(T, 3, 3): R raised to each weight (rotation vector scaled by w)."""
    from scipy.spatial.transform import Rotation

    rv = Rotation.from_matrix(R).as_rotvec()
    return Rotation.from_rotvec(w[:, None] * rv[None]).as_matrix()


class TrajectoryAugmenter:
    """``augment(demo, count=4, seed=0, xy_range=0.05, yaw_range=0.3, post_release="remap")`` -> ``count`` demos.

    ``demo``: a canonical :class:`rwsdk.HOIDemo` or :class:`rwsdk.CanonicalActions` (its gripper actions' segments
    are the holds). T_o is sampled uniformly: translation in [-xy_range, xy_range]^2 [m], yaw in
    [-yaw_range, yaw_range] [rad] about the held object's initial position (the reachable set; the replay check
    drops what the arm cannot do). Each output carries the holds as its segments (where the demo had none) and
    ``provenance["augmentation"]`` records T_o, the draw, where the holds came from and the hold intervals.

    Raises:
        AugmentationRejected: no hand holds an object (e.g. the HOT3D excerpt: nothing is lifted).
        ValidationError: not canonical, a bad option, the held object never valid.
    """

    name = "trajectory"
    embodiment_kinds = frozenset({"arm", "hand", "arm+hand"})  # it moves the hands and the object, not a body track

    def augment(
        self,
        demo: Any,
        count: int = 4,
        seed: int = 0,
        xy_range: float = 0.05,
        yaw_range: float = 0.3,
        post_release: str = "remap",
        **options: Any,
    ) -> list[HOIDemo]:
        if options:
            raise ValidationError("trajectory.options", "count, seed, xy_range, yaw_range, post_release", str(sorted(options)))
        if count < 1 or xy_range < 0 or yaw_range < 0:
            raise ValidationError(
                "trajectory.options", "count >= 1, ranges >= 0", f"count={count}, xy={xy_range}, yaw={yaw_range}"
            )
        if post_release not in POST_RELEASE:
            raise ValidationError("trajectory.post_release", f"one of {POST_RELEASE}", repr(post_release))
        holds = find_holds(demo, self.name)
        src = holds.demo
        obj = src.object(holds.object)
        ok = np.flatnonzero(obj.valid)
        if len(ok) == 0:
            raise ValidationError(f"trajectory.demo.objects[{obj.name}]", "a valid frame", "none")
        origin = obj.poses[ok[0], :3, 3]
        rng = np.random.default_rng(seed)
        out = []
        for k in range(count):
            dxy = rng.uniform(-xy_range, xy_range, 2)
            yaw = float(rng.uniform(-yaw_range, yaw_range))
            record = {"index": k, "seed": seed, "dxy_m": dxy.tolist(), "yaw_rad": yaw, "post_release": post_release}
            out.append(self.apply(src, object_transform(origin, dxy, yaw), holds, record, post_release))
        return out

    def apply(
        self, demo: HOIDemo, T_o: NDArray[np.float64], holds: Holds, record: dict[str, Any], post_release: str = "remap"
    ) -> HOIDemo:
        """The demo with T_o applied (module doc); ``record`` goes to ``provenance['augmentation']``."""
        R = T_o[:3, :3]
        first = holds.first_start
        last = holds.last_end if post_release == "remap" else None
        hands, kept = [], []
        for h in demo.hands:
            if h.side != holds.side:
                hands.append(h)
                kept.append(h.side)
                continue
            p = h.wrist_pose[:, :3, 3] if h.wrist_pose is not None else h.keypoints[:, 0]
            try:
                p_new = remap(p, T_o, first, last)
            except ValidationError as exc:
                raise AugmentationRejected(self.name, str(exc)) from None
            start = np.flatnonzero(np.isfinite(p).all(axis=1))
            w = blend_weights(len(p), first, last, int(start[0]) if len(start) else 0)
            R_t = _rotations(R, w)
            kp = np.einsum("tij,tkj->tki", R_t, h.keypoints - p[:, None]) + p_new[:, None]
            wrist = None
            if h.wrist_pose is not None:
                wrist = h.wrist_pose.copy()
                wrist[:, :3, :3] = R_t @ h.wrist_pose[:, :3, :3]
                wrist[:, :3, 3] = p_new
            hands.append(dataclasses.replace(h, keypoints=kp, wrist_pose=wrist))
        objects = [dataclasses.replace(o, poses=T_o @ o.poses) if o.name == holds.object else o for o in demo.objects]
        prov = dict(demo.provenance)
        prov["augmentation"] = [
            *prov.get("augmentation", []), {"name": self.name, "T_o": T_o.tolist(), **record, **holds.record()}
        ]  # fmt: skip
        dropped = [n for n, v in (("camera", demo.camera), ("body track", demo.body)) if v is not None]
        notes = [f"trajectory: {', '.join(dropped)} dropped"] if dropped else []
        notes += [f"trajectory: the {s} hand (not holding {holds.object}) kept as recorded" for s in kept]
        others = [o.name for o in demo.objects if o.name != holds.object]
        if others:
            notes.append(f"trajectory: objects {others} kept where recorded (only {holds.object} moved)")
        if notes:  # images and body joints are not transformed: keep nothing stale
            prov["conversions"] = [*prov.get("conversions", []), *notes]
        out = demo.replace(hands=tuple(hands), objects=tuple(objects), camera=None, body=None, provenance=prov)
        return holds.labelled_demo(out)
