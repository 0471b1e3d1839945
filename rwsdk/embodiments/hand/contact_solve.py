"""Retargeting with the contact-preserving term (see :mod:`rwsdk.embodiments.hand.contact`); ``self`` is the HandEmbodiment."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from rwsdk.core.demo import HOIDemo
    from rwsdk.embodiments.hand.embodiment import KeypointSolve


def solve_with_contact(self, demo, kp, local, frames, valid, objective, c_thr, c_w, options, passes: int = 5):
    """Contact targets for touching tips, plus object half-spaces re-linearised at the reached tips ``passes`` times."""
    from rwsdk.embodiments.hand.contact import contact_targets, half_spaces

    sd, tips = self.side_spec, self.tip_indices
    palm = np.where(valid[:, None, None], frames, np.eye(4)) @ np.linalg.inv(sd.wrist)
    radii = np.array([sd.points[i].radius for i in tips])
    ct = contact_targets(demo, kp[:, [sd.points[i].keypoint for i in tips]], valid, palm, radii, c_thr)
    idx = np.array(tips, dtype=np.int64)
    extra = (idx, np.full(len(tips), -1, dtype=np.int64), np.nan_to_num(ct.targets), ct.mask * c_w)
    res = self.solve_keypoints(local, valid, objective=objective, extra_terms=extra, **options)
    w_h = 10.0 * max(c_w, 1.0) * float(self.spec.retarget["penetration_weight"])
    for _ in range(passes):
        reached = np.einsum("tij,tkj->tki", palm[:, :3, :3], res.tips) + palm[:, None, :3, 3]
        c, n, active = half_spaces(demo, reached, valid, palm, radii, near=0.03)
        h = (idx, np.ascontiguousarray(c), np.ascontiguousarray(n), active * w_h)
        res = self.solve_keypoints(local, valid, objective=objective, extra_terms=extra, half_space_terms=h, **options)
    return res, ct


def contact_metrics(self, demo: HOIDemo, res: KeypointSolve, frames, valid, ct) -> dict[str, Any]:
    """Contact numbers [m]: robot tip to its contact target, and the deepest tip-sphere penetration of an object."""
    from rwsdk.embodiments.hand.contact import penetration_depths

    palm = np.where(valid[:, None, None], frames, np.eye(4)) @ np.linalg.inv(self.side_spec.wrist)
    tips_demo = np.einsum("tij,tkj->tki", palm[:, :3, :3], res.tips) + palm[:, None, :3, 3]
    radii = np.array([self.side_spec.points[i].radius for i in self.tip_indices])
    depth = penetration_depths(demo, tips_demo, valid, radii)
    gap = np.linalg.norm(res.tips - np.nan_to_num(ct.targets), axis=-1)[ct.mask]
    return {
        "contact_tips": int(ct.mask.sum()),
        "contact_err_mean_m": float(gap.mean()) if gap.size else None,
        "contact_err_max_m": float(gap.max()) if gap.size else None,
        "object_penetration_max_m": float(depth.max()),
    }
