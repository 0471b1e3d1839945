"""Packing a solved hand sequence into a :class:`rwsdk.RobotTrajectory` with its hand metrics."""

from __future__ import annotations

import numpy as np

from rwsdk.core.trajectory import RobotTrajectory
from rwsdk.embodiments.hand import hand_metrics


def hand_trajectory(
    self, ts, res, frames, valid, objective: str, wrist: str, options: dict, extra_metrics: dict | None = None
) -> RobotTrajectory:
    """The RobotTrajectory of a solved sequence: q, palm poses (floating or fixed), residuals, ``hand_metrics``.

    ``self``: the :class:`~rwsdk_hands.HandEmbodiment`; ``res``: its :class:`~rwsdk.embodiments.hand.embodiment.KeypointSolve`;
    ``frames``: (T, 4, 4) human wrist poses in the demo frame; ``valid``: (T,) frames solved.
    """
    from rwsdk.conventions import invert_pose

    sd = self.side_spec
    err = hand_metrics.tip_errors(res.tips, res.tip_targets)
    pos = np.where(valid, err.mean(axis=1), np.nan)
    palm_in_wrist = invert_pose(sd.wrist)
    if wrist == "fixed":
        ee = np.broadcast_to(palm_in_wrist, (len(ts), 4, 4)).copy()
    else:
        good = np.flatnonzero(valid)
        src = np.maximum.accumulate(np.where(valid, np.arange(len(ts)), -1))
        src = np.where(src < 0, good[0] if good.size else 0, src)  # before the first valid frame: the first one
        ee = frames[src] @ palm_in_wrist if good.size else np.broadcast_to(palm_in_wrist, (len(ts), 4, 4)).copy()
    if res.base is not None:  # the movable palm of contact-aware retargeting: its displacement, in the palm frame
        ee = ee @ res.base
    thumb = next(i for i, j in enumerate(self.tip_indices) if sd.points[j].finger == "thumb")
    s = self.spec.scaling if options.get("scaling") is None else float(options["scaling"])
    human_d = np.linalg.norm(res.tip_targets - res.tip_targets[:, thumb : thumb + 1], axis=-1) / s
    thr = float(options.get("pinch_threshold", 0.025))
    pinch = hand_metrics.pinch_error(res.tips[valid], res.tip_targets[valid], human_d[valid], thumb, thr)
    lo, hi = self.joint_limits()
    metrics = hand_metrics.summarize(err, valid, res.q, lo, hi, pinch, s, objective) | (extra_metrics or {})
    return RobotTrajectory(
        embodiment=self.name,
        joint_names=self.kinematics.names,
        timestamps=ts,
        q=res.q,
        ee_poses=ee,
        pos_residual=pos,
        converged=res.converged,
        limit_violation=((res.q < lo - 1e-9) | (res.q > hi + 1e-9)).any(axis=1),
        metadata={
            "backend": "builtin",
            "solver": "rwsdk_hands LM (numba)",
            "objective": objective,
            "wrist": wrist,
            "ee_frame": sd.palm_frame,
            "hand_metrics": metrics,
            "iterations_mean": float(res.iterations[valid].mean()) if valid.any() else 0.0,
        },
    )
