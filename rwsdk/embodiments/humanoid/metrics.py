"""Humanoid metrics of a solved sequence, recomputed from the configurations by forward kinematics.

- keypoint error [m]: distance of each active robot point to its scaled human target (mean, max);
- foot sliding [m per contact frame]: horizontal displacement of the sole centre between consecutive
  frames in which that foot is in contact (mean and max);
- ground penetration [m]: the deepest sole corner below z = 0 over all frames;
- jitter [rad/s^2]: mean |second finite difference| of the actuated joints over dt^2.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.humanoid.model import HumanoidModel


def forward_points(hm: HumanoidModel, qs: NDArray[np.float64]) -> tuple[NDArray, NDArray, NDArray]:
    """Body points (T, K, 3), sole corners (T, 2, C, 3) and sole centres (T, 2, 3) [m] of configurations (T, nq)."""
    import pinocchio as pin

    K, C = len(hm.point_ids), hm.corner_ids.shape[1]
    pts, corners = np.empty((len(qs), K, 3)), np.empty((len(qs), 2, C, 3))
    for t, q in enumerate(qs):
        pin.framesForwardKinematics(hm.model, hm.data, q)
        pts[t] = [hm.data.oMf[i].translation for i in hm.point_ids]
        corners[t] = [[hm.data.oMf[int(i)].translation for i in side] for side in hm.corner_ids]
    return pts, corners, corners.mean(axis=2)


def humanoid_metrics(
    hm: HumanoidModel,
    qs: NDArray[np.float64],
    targets: NDArray[np.float64],
    active: NDArray[np.bool_],
    contact: NDArray[np.bool_],
    timestamps: NDArray[np.float64],
    floor: float = 0.0,
) -> tuple[dict[str, Any], NDArray[np.float64]]:
    """The metrics dict and the per-frame mean keypoint error (T,) [m].

    Args:
        qs: (T, nq); targets: (T, K, 3) [m]; active: (K,) points with a position task;
        contact: (2, T) left/right contact masks; timestamps: (T,) [s]; floor: [m] floor height.
    """
    pts, corners, soles = forward_points(hm, qs)
    err = np.linalg.norm(pts[:, active] - targets[:, active], axis=-1)
    slide = []
    for side in (0, 1):
        both = contact[side][1:] & contact[side][:-1]
        d = np.linalg.norm(np.diff(soles[:, side, :2], axis=0), axis=-1)
        slide.extend(d[both].tolist())
    slide_arr = np.array(slide)
    dt = float(np.mean(np.diff(timestamps))) if len(timestamps) > 1 else 1.0
    jitter = float(np.abs(np.diff(qs[:, 7:], n=2, axis=0)).mean() / dt**2) if len(qs) > 2 else 0.0
    metrics = {
        "keypoint_error_mean_m": float(err.mean()),
        "keypoint_error_max_m": float(err.max()),
        "foot_sliding_m_per_contact_frame": float(slide_arr.mean()) if len(slide_arr) else 0.0,
        "foot_sliding_max_m": float(slide_arr.max()) if len(slide_arr) else 0.0,
        "contact_frames": [int(contact[0].sum()), int(contact[1].sum())],
        "max_ground_penetration_m": float(max(0.0, floor - corners[..., 2].min())),
        "jitter_rad_s2": jitter,
    }
    return metrics, err.mean(axis=1)


def interaction_metrics(
    hm: HumanoidModel,
    qs: NDArray[np.float64],
    interactions: tuple,
    arm_points: tuple[int, ...],
    human_pelvis: NDArray[np.float64],
) -> dict[str, dict[str, Any]]:
    """Per object with a mesh, the hand-object metrics of a solve (forward kinematics of ``qs`` (T, nq)).

    - ``contact_frames``: [left, right] frames the human hand touches the object (the robot's hand is pulled to it);
    - ``hand_to_surface_mean_m`` / ``_max_m``: over those frames, |signed distance of the hand contact point to
      the mesh surface - the hand radius| (0: the hand sphere touches the surface); ``within_2cm_fraction``;
    - ``max_penetration_m``: over all frames, the deepest hand sphere, wrist or elbow point (``arm_points``: body-point
      indices) inside the object (mesh, or its convex hull when the mesh is not watertight);
    - ``object_deviation_mean_m`` / ``_max_m``: how differently the object sits relative to the body than the
      human's: |(p_robot - base_robot) - (p_human - pelvis_human)| with horizontal body positions (heights absolute);
    - ``object_step_max_m`` and ``human_object_step_max_m``: the largest per-frame object displacement of each.
    """
    import pinocchio as pin

    from rwsdk.embodiments.humanoid.interaction import to_local

    T = len(qs)
    hands, arms, base = np.empty((T, 2, 3)), np.empty((T, len(arm_points), 3)), np.empty((T, 3))
    for t, q in enumerate(qs):
        pin.framesForwardKinematics(hm.model, hm.data, q)
        hands[t] = [hm.data.oMf[i].translation for i in hm.hand_ids]
        arms[t] = [hm.data.oMf[hm.point_ids[k]].translation for k in arm_points]
        base[t] = hm.data.oMf[hm.base_id].translation
    radius = np.asarray(hm.hand_radius, float)
    out: dict[str, dict[str, Any]] = {}
    for o in interactions:
        if o.geometry is None:
            continue
        local_h = to_local(o.poses, hands)
        # exact where a point may be inside (the penetration) and for the hands on their contact frames (the gap)
        sd_h = o.geometry.signed_distance(local_h.reshape(-1, 3), reach=0.0).reshape(T, 2) - radius
        on = o.contact.T
        if on.any():
            sd_h[on] = o.geometry.signed_distance(local_h[on]) - radius[np.nonzero(on)[1]]
        sd_a = o.geometry.signed_distance(to_local(o.poses, arms).reshape(-1, 3), reach=0.0).reshape(T, -1)
        gap = np.abs(sd_h.T[o.contact])
        body_r, body_h = base.copy(), human_pelvis.astype(float).copy()
        body_r[:, 2] = body_h[:, 2] = 0.0
        dev = np.linalg.norm((o.poses[:, :3, 3] - body_r) - (o.human_poses[:, :3, 3] - body_h), axis=1)
        step = np.linalg.norm(np.diff(o.poses[:, :3, 3], axis=0), axis=1)
        step_h = np.linalg.norm(np.diff(o.human_poses[:, :3, 3], axis=0), axis=1)
        out[o.name] = {
            "contact_frames": [int(o.contact[0].sum()), int(o.contact[1].sum())],
            "hand_to_surface_mean_m": float(gap.mean()) if gap.size else None,
            "hand_to_surface_max_m": float(gap.max()) if gap.size else None,
            "within_2cm_fraction": float((gap <= 0.02).mean()) if gap.size else None,
            "max_penetration_m": float(max(0.0, -min(sd_h.min(), sd_a.min() if sd_a.size else 0.0))),
            "object_scale": o.scale,
            "object_deviation_mean_m": float(dev.mean()),
            "object_deviation_max_m": float(dev.max()),
            "object_step_max_m": float(step.max()) if step.size else 0.0,
            "human_object_step_max_m": float(step_h.max()) if step_h.size else 0.0,
        }
    return out


def points_penetration(
    hm: HumanoidModel, qs: NDArray[np.float64], interactions: tuple, points: tuple[tuple, ...]
) -> dict[str, float]:
    """Per object with a mesh, the deepest of the sphere ``points`` ((Pinocchio frame id, offset (3,) [m], radius
    [m], ...) each: a ``[hands]`` robot's finger points) inside it [m] over all frames of ``qs`` (T, nq) (0: none)."""
    import pinocchio as pin

    from rwsdk.embodiments.humanoid.interaction import to_local

    if not points:
        return {}
    radius = np.array([pt[2] for pt in points], float)
    x = np.empty((len(qs), len(points), 3))
    for t, q in enumerate(qs):
        pin.framesForwardKinematics(hm.model, hm.data, q)
        x[t] = [hm.data.oMf[int(pt[0])].act(np.asarray(pt[1], float)) for pt in points]
    out = {}
    for o in interactions:
        if o.geometry is None:
            continue
        sd = o.geometry.signed_distance(to_local(o.poses, x).reshape(-1, 3), reach=0.0).reshape(len(qs), -1) - radius
        out[o.name] = float(max(0.0, -sd.min()))
    return out
