"""The ``trajectory`` augmenter (DemoGen-style): the object moved by T_o, the hand motion adapted to it.

Hold segments (and everything after the first hold) get the object-frame rigid transform T_o on every
waypoint. The non-hold segments before the first hold have their wrist translation remapped linearly between
new anchors, p~_t = p^_s + a_t (p^_e - p^_s) + [p_t - (p_s + a_t (p_e - p_s))], a_t = (t - s) / (e - s), with
p^_s = p_s (the start is kept) and p^_e = T_o p_e (the grasp moves with the object), and the orientation
change R_delta of T_o applied. Keypoints follow their wrist rigidly: x' = R_delta (x - p_t) + p~_t.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import rot_z
from rwsdk.core.demo import HOIDemo
from rwsdk.errors import ValidationError


def object_transform(origin: NDArray[np.float64], dxy: NDArray[np.float64], yaw: float) -> NDArray[np.float64]:
    """T_o (4, 4): rotate by ``yaw`` [rad] about the vertical through ``origin`` (3,) [m], then shift by ``dxy`` (2,) [m]."""
    T = np.eye(4)
    R = rot_z(yaw)
    T[:3, :3] = R
    T[:3, 3] = origin - R @ origin + np.array([dxy[0], dxy[1], 0.0])
    return T


def remap(p: NDArray[np.float64], T_o: NDArray[np.float64], first_hold: int) -> NDArray[np.float64]:
    """(T, 3) wrist positions [m] -> new positions: anchor remap on [0, first_hold), T_o from first_hold on."""
    out = p @ T_o[:3, :3].T + T_o[:3, 3]
    s, e = 0, first_hold
    if e > s:
        p_s, p_e = p[s], p[e]
        if not (np.isfinite(p_s).all() and np.isfinite(p_e).all()):
            raise ValidationError("trajectory.augment", "a valid wrist at frames 0 and the first hold start", f"frames {s}, {e}")
        hat_s, hat_e = p_s, T_o[:3, :3] @ p_e + T_o[:3, 3]
        a = (np.arange(s, e) - s) / (e - s)
        out[s:e] = hat_s + a[:, None] * (hat_e - hat_s) + (p[s:e] - (p_s + a[:, None] * (p_e - p_s)))
    return out


class TrajectoryAugmenter:
    """``augment(demo, count=4, seed=0, xy_range=0.05, yaw_range=0.3)`` -> ``count`` new canonical demos.

    T_o is sampled uniformly: translation in [-xy_range, xy_range]^2 [m], yaw in [-yaw_range, yaw_range] [rad]
    about the object's initial position (the reachable set; the replay check drops what the arm cannot do).

    Raises:
        ValidationError: not canonical, no object, no hold segment, a bad option.
    """

    name = "trajectory"
    embodiment_kinds = frozenset({"arm", "hand", "arm+hand"})  # it moves the hands and the object, not a body track

    def augment(
        self, demo: HOIDemo, count: int = 4, seed: int = 0, xy_range: float = 0.05, yaw_range: float = 0.3, **options: Any
    ) -> list[HOIDemo]:
        if options:
            raise ValidationError("trajectory.options", "count, seed, xy_range, yaw_range", str(sorted(options)))
        if demo.frame != "canonical":
            raise ValidationError("trajectory.demo.frame", "'canonical'", repr(demo.frame))
        if count < 1 or xy_range < 0 or yaw_range < 0:
            raise ValidationError(
                "trajectory.options", "count >= 1, ranges >= 0", f"count={count}, xy={xy_range}, yaw={yaw_range}"
            )
        holds = [s for s in demo.segments if s.label == "hold"]
        if not holds or not demo.objects:
            raise ValidationError(
                "trajectory.demo", "a hold segment and an object", f"segments {[s.label for s in demo.segments]}"
            )
        first = min(s.start for s in holds)
        obj = demo.object(holds[0].object) if holds[0].object else demo.objects[0]
        ok = np.flatnonzero(obj.valid)
        if len(ok) == 0:
            raise ValidationError(f"trajectory.demo.objects[{obj.name}]", "a valid frame", "none")
        origin = obj.poses[ok[0], :3, 3]
        rng = np.random.default_rng(seed)
        out = []
        for k in range(count):
            dxy = rng.uniform(-xy_range, xy_range, 2)
            yaw = float(rng.uniform(-yaw_range, yaw_range))
            out.append(
                self.apply(
                    demo,
                    object_transform(origin, dxy, yaw),
                    first,
                    {"index": k, "seed": seed, "dxy_m": dxy.tolist(), "yaw_rad": yaw},
                )
            )
        return out

    def apply(self, demo: HOIDemo, T_o: NDArray[np.float64], first_hold: int, record: dict[str, Any]) -> HOIDemo:
        """The demo with T_o applied (see the module docstring); ``record`` goes to ``provenance['augmentation']``."""
        R = T_o[:3, :3]
        hands = []
        for h in demo.hands:
            p = h.wrist_pose[:, :3, 3] if h.wrist_pose is not None else h.keypoints[:, 0]
            p_new = remap(p, T_o, first_hold)
            kp = (h.keypoints - p[:, None]) @ R.T + p_new[:, None]
            wrist = None
            if h.wrist_pose is not None:
                wrist = h.wrist_pose.copy()
                wrist[:, :3, :3] = R @ h.wrist_pose[:, :3, :3]
                wrist[:, :3, 3] = p_new
            hands.append(dataclasses.replace(h, keypoints=kp, wrist_pose=wrist))
        objects = [dataclasses.replace(o, poses=T_o @ o.poses) for o in demo.objects]
        prov = dict(demo.provenance)
        prov["augmentation"] = [*prov.get("augmentation", []), {"name": self.name, "T_o": T_o.tolist(), **record}]
        dropped = [n for n, v in (("camera", demo.camera), ("body track", demo.body)) if v is not None]
        if dropped:  # images and body joints are not transformed: keep nothing stale
            prov["conversions"] = [*prov.get("conversions", []), f"trajectory: {', '.join(dropped)} dropped"]
        return demo.replace(hands=tuple(hands), objects=tuple(objects), camera=None, body=None, provenance=prov)
