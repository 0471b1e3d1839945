"""Upper-body-only demos: wrists from an HOI demo's hand tracks, the robot standing still.

A demo without a body track (hands and objects only, canonical frame: origin at the object, y = the
approach direction, z up) is retargeted with the robot standing behind the object facing +y: its feet
are locked flat at the standing posture, the base holds its standing height and heading, and each valid
hand's wrist position is a target of that robot wrist point (no scaling: the positions are where the
object is). The floor is ``floor_z`` [m] in the canonical frame (default -0.75: the object on a table);
the stance is ``stand_off`` [m] behind the mean wrist position (default: 0.8 x the robot's arm length).
Frames where a hand is invalid have no target for that wrist.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rwsdk.core.demo import HOIDemo
from rwsdk.embodiments.humanoid.model import HumanoidModel, frame_positions
from rwsdk.embodiments.humanoid.spec import HumanoidSpec
from rwsdk.embodiments.humanoid.targets import SequenceTargets
from rwsdk.errors import ValidationError

_FACE_Y = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # robot x (forward) -> canonical +y


def _arm_length(spec: HumanoidSpec, home_pts: NDArray) -> float:
    names = [p.human for p in spec.body_map]
    s, e, w = (home_pts[names.index(f"right_{j}")] for j in ("shoulder", "elbow", "wrist"))
    return float(np.linalg.norm(e - s) + np.linalg.norm(w - e))


def upper_body_targets(
    spec: HumanoidSpec, hm: HumanoidModel, demo: HOIDemo, *, floor_z: float = -0.75, stand_off: float | None = None
) -> tuple[SequenceTargets, NDArray[np.float64], NDArray[np.bool_]]:
    """Targets (T frames), per-frame point weights (T, K) and the active points (K,) of a hands-only demo."""
    names = [p.human for p in spec.body_map]
    n = demo.num_frames
    wrists: dict[str, tuple[NDArray, NDArray]] = {}
    for h in demo.hands:
        wrists[h.side] = (np.asarray(h.wrist_pose)[:, :3, 3], np.asarray(h.valid, bool))
    if not wrists or not any(v.any() for _, v in wrists.values()):
        raise ValidationError("demo.hands", "at least one hand track with a valid frame (upper-body retargeting)", "none")
    home_pts = frame_positions(hm, hm.q_home, hm.point_ids)
    home_corners = frame_positions(hm, hm.q_home, hm.corner_ids)
    reach = 0.8 * _arm_length(spec, home_pts) if stand_off is None else float(stand_off)
    all_w = np.concatenate([p[v] for p, v in wrists.values()])
    stance = np.array([all_w[:, 0].mean(), all_w[:, 1].mean() - reach, floor_z])
    lift = -home_corners[:, 2].min()  # home posture with the soles on the floor
    place = lambda p: stance + (p + np.array([0.0, 0.0, lift])) @ _FACE_Y.T  # noqa: E731 - robot home frame -> canonical
    pts = np.tile(place(home_pts), (n, 1, 1))
    weights = np.zeros((n, len(names)))
    weights[:, 0] = spec.point("pelvis").weight
    for side, (p, v) in wrists.items():
        k = names.index(f"{side}_wrist")
        pts[v, k] = p[v]
        weights[v, k] = spec.point(f"{side}_wrist").weight
    import pinocchio as pin

    pin.framesForwardKinematics(hm.model, hm.data, hm.q_home)
    feet = np.empty((2, n, 4, 4))
    for s in (0, 1):
        M = hm.data.oMf[hm.foot_ids[s]].homogeneous.copy()
        M[:3, 3] = place(M[:3, 3])
        M[:3, :3] = _FACE_Y @ M[:3, :3]
        feet[s] = M
    rot = np.tile(_FACE_Y, (n, 1, 1))
    active = np.zeros(len(names), bool)
    active[0] = True
    active[[names.index(f"{s}_wrist") for s in wrists]] = True
    return SequenceTargets(pts, rot, rot.copy(), np.ones((2, n), bool), feet, floor_z), weights, active
