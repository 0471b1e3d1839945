"""The ``penetration_resolver`` estimator: moves each hand rigidly out of the objects it penetrates."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from rwsdk.core import HandTrack, HOIDemo
from rwsdk.errors import ValidationError
from rwsdk_physical.distance import sphere_clearance
from rwsdk_physical.hand_spheres import hand_spheres
from rwsdk_physical.penetration import StageWeights, resolve_frame, rigid_motion


@dataclass(frozen=True, eq=False)
class PenetrationReport:
    """Result of :class:`PenetrationResolver` on a demo of T frames and H hands (``sides`` order).

    Attributes:
        demo: the demo with every hand's keypoints and wrist_pose moved rigidly (objects unchanged).
        sides: (H,) hand sides, the second axis of the arrays below.
        depth_before_max, depth_before_mean, depth_after_max, depth_after_mean: (T, H) [m]
            penetration depth (max / mean over penetrating spheres; 0 when none) before and after;
            NaN on frames where the hand is invalid or no object with a mesh is valid.
        translation: (T, H, 3) [m] applied translation; rotation: (T, H, 3) [rad] rotation vector
            about the wrist; translation_norm, rotation_angle: (T, H) their magnitudes.
        changed: (T, H) bool, frames that were moved.
    """

    demo: HOIDemo
    sides: tuple[str, ...]
    depth_before_max: NDArray[np.float64]
    depth_before_mean: NDArray[np.float64]
    depth_after_max: NDArray[np.float64]
    depth_after_mean: NDArray[np.float64]
    translation: NDArray[np.float64]
    rotation: NDArray[np.float64]
    translation_norm: NDArray[np.float64]
    rotation_angle: NDArray[np.float64]
    changed: NDArray[np.bool_]
    options: dict[str, Any] = field(default_factory=dict)


def _depths(clearances: list[NDArray]) -> tuple[float, float]:
    g = np.concatenate(clearances) if clearances else np.zeros(0)
    pen = -g[g < 0]
    return (float(pen.max()), float(pen.mean())) if len(pen) else (0.0, 0.0)


class PenetrationResolver:
    """Removes hand-object penetration frame by frame (options: ``tolerance`` [m], frames whose
    deepest penetration is at most this are left exactly as they are, default 5e-4; and the
    :class:`~rwsdk_physical.penetration.StageWeights` fields). Objects without a mesh are ignored."""

    name = "penetration_resolver"
    capabilities: ClassVar[frozenset[str]] = frozenset({"demo_input"})  # rwsdk.plugins.protocols.Estimator
    conformance: ClassVar[dict[str, Any]] = {"budget": {"estimate_s": 30.0}}

    def estimate(self, demo: HOIDemo, **options: Any) -> PenetrationReport:
        if not isinstance(demo, HOIDemo):
            raise ValidationError("demo", "an HOIDemo", type(demo).__name__)
        tolerance = float(options.pop("tolerance", 5e-4))
        known = {f.name for f in fields(StageWeights)}
        unknown = sorted(set(options) - known)
        if unknown:
            raise ValidationError("PenetrationResolver options", f"among tolerance, {sorted(known)}", f"{unknown}")
        w = StageWeights(**options)
        objects = [(o, o.load_mesh()) for o in demo.objects if o.mesh is not None]
        T, H = demo.num_frames, len(demo.hands)
        out = {k: np.full((T, H), np.nan) for k in ("bmax", "bmean", "amax", "amean")}
        trans, rot = np.zeros((T, H, 3)), np.zeros((T, H, 3))
        hands = []
        for j, hand in enumerate(demo.hands):
            kp, wp = hand.keypoints.copy(), None if hand.wrist_pose is None else hand.wrist_pose.copy()
            prev = (np.zeros(3), np.zeros(3))
            for t in range(T):
                live = [(mesh, o.poses[t]) for o, mesh in objects if o.valid[t]]
                present = hand.keypoint_valid[t]
                if not hand.valid[t] or not live or not present[0]:
                    prev = (np.zeros(3), np.zeros(3))
                    continue
                c0, r = hand_spheres(kp[t], present)
                wrist = kp[t, 0].copy()

                def evaluate(delta: NDArray, omega: NDArray, c0=c0, r=r, wrist=wrist, live=live) -> tuple:
                    A = rigid_motion(wrist, delta, omega)
                    c = c0 @ A[:3, :3].T + A[:3, 3]
                    gs, ns = zip(*(sphere_clearance(m, P, c, r, w.reach) for m, P in live))
                    return np.concatenate(gs), np.concatenate(ns), np.tile(c, (len(live), 1))

                g0 = evaluate(np.zeros(3), np.zeros(3))[0]
                out["bmax"][t, j], out["bmean"][t, j] = _depths([g0])
                if out["bmax"][t, j] <= tolerance:
                    out["amax"][t, j], out["amean"][t, j] = out["bmax"][t, j], out["bmean"][t, j]
                    prev = (np.zeros(3), np.zeros(3))
                    continue
                delta, omega = resolve_frame(evaluate, wrist, prev, w)
                out["amax"][t, j], out["amean"][t, j] = _depths([evaluate(delta, omega)[0]])
                A = rigid_motion(wrist, delta, omega)
                kp[t] = kp[t] @ A[:3, :3].T + A[:3, 3]
                if wp is not None:
                    wp[t] = A @ wp[t]
                trans[t, j], rot[t, j], prev = delta, omega, (delta, omega)
            hands.append(
                HandTrack(**{**{f.name: getattr(hand, f.name) for f in fields(HandTrack)}, "keypoints": kp, "wrist_pose": wp})
            )
        moved = demo.replace(hands=tuple(hands))
        tn, ra = np.linalg.norm(trans, axis=2), np.linalg.norm(rot, axis=2)
        return PenetrationReport(
            moved, tuple(h.side for h in demo.hands), out["bmax"], out["bmean"], out["amax"], out["amean"],
            trans, rot, tn, ra, (tn > 0) | (ra > 0), {"tolerance": tolerance, **w.__dict__},
        )  # fmt: skip
