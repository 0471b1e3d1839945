"""Retargeting with the contact-preserving term (see :mod:`rwsdk.embodiments.hand.contact`); ``self`` is the HandEmbodiment.

1. Human tips in contact (hysteresis on their signed distance to the object meshes) get robot targets on the surface
   (``contact_weight``).
2. The palm may move (:mod:`rwsdk.embodiments.hand.palm_base`, bounded) where the hand is in contact: free on contact
   frames, stiffening geometrically over ``ramp`` frames away from them to ``stiff`` x its weight, so the palm
   follows the human's wrist outside contact and blends in and out smoothly.
3. Object half-spaces (tangent planes at the reached points, pushed out by the point's radius) keep every spec
   point's sphere out (fingertips and the intermediate finger points: without the latter the finger links entered
   the TACO roller 9-14 mm while the tips stayed out):
   up to ``passes`` cutting-plane passes (stopping once no tip sphere enters deeper than ``tolerance`` and every
   contact tip is within ``touch``), each adding the planes at the tips the previous solve reached (keeping only
   the latest planes oscillated on TACO: a tip pushed out of one plane went back in through the old one).
4. A contact tip is also held onto its own tangent plane from outside (the plane at its reached closest point,
   facing in, ``surface_factor`` x ``weight``; the latest plane only): a tip the hand cannot bring to the human's
   contact point (Dex3's middle finger, 57 mm from its index) slides to a surface point it reaches instead of
   stopping short in the air.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.hand.contact import OFF, ON, Surfaces, contact_targets, half_spaces, tip_gaps
from rwsdk.embodiments.hand.palm_base import PalmFreedom
from rwsdk.errors import ValidationError

if TYPE_CHECKING:
    from rwsdk.embodiments.hand.contact import ContactTargets
    from rwsdk.embodiments.hand.embodiment import KeypointSolve


@dataclass(frozen=True)
class ContactOptions:
    """The ``contact_*`` options of :meth:`HandEmbodiment.retarget` (lengths [m])."""

    on: float = ON
    off: float = OFF
    weight: float = 50.0
    passes: int = 8
    tolerance: float = 0.0005
    touch: float = 0.001
    surface_factor: float = 10.0
    max_iter: int = 100
    near: float = 0.03
    palm: PalmFreedom | None = field(default_factory=PalmFreedom)
    ramp: int = 10
    stiff: float = 1e4

    @classmethod
    def pop(cls, options: dict[str, Any]) -> ContactOptions:
        """Take ``contact_threshold``, ``contact_release``, ``contact_weight``, ``contact_passes`` and ``contact_palm``
        (True / False / a PalmFreedom / a dict of its fields) out of ``options``.

        Raises:
            ValidationError: a value out of range or of the wrong type.
        """
        d = cls()
        on = float(options.pop("contact_threshold", d.on))
        off = float(options.pop("contact_release", max(d.off, on)))
        weight = float(options.pop("contact_weight", d.weight))
        passes = int(options.pop("contact_passes", d.passes))
        palm: Any = options.pop("contact_palm", True)
        if not (0.0 < on <= off) or weight < 0 or passes < 0:
            raise ValidationError(
                "contact options", "0 < contact_threshold <= contact_release, contact_weight >= 0, contact_passes >= 0",
                f"threshold {on}, release {off}, weight {weight}, passes {passes}",
            )  # fmt: skip
        if palm is True:
            palm = d.palm
        elif palm is False or palm is None:
            palm = None
        elif isinstance(palm, dict):
            try:
                palm = PalmFreedom(**palm)
            except TypeError as exc:
                raise ValidationError("contact_palm", "PalmFreedom fields", str(sorted(palm))) from exc
        elif not isinstance(palm, PalmFreedom):
            raise ValidationError("contact_palm", "True, False, a PalmFreedom or a dict of its fields", repr(palm))
        return replace(d, on=on, off=off, weight=weight, passes=passes, palm=palm)


def palm_weights(mask: NDArray[np.bool_], palm: PalmFreedom, ramp: int, stiff: float) -> NDArray[np.float64]:
    """(T, 6) base posture weights: the palm's own on frames with a tip in contact, x ``stiff`` from ``ramp`` frames
    away, geometric in between."""
    touching = np.asarray(mask.any(axis=1), dtype=bool)
    T = touching.shape[0]
    far = np.full(T, float(ramp))
    where = np.flatnonzero(touching)
    if where.size:
        far = np.minimum(np.abs(np.arange(T)[:, None] - where[None, :]).min(axis=1), ramp).astype(float)
    scale = stiff ** (far / max(ramp, 1))
    _, _, wb, _ = palm.arrays()
    return np.ascontiguousarray(scale[:, None] * wb[None, :])


def runs(flags: NDArray[np.bool_]) -> list[list[int]]:
    """[start, end) index runs where ``flags`` (T,) is True."""
    d = np.diff(np.concatenate([[0], np.asarray(flags, dtype=np.int8), [0]]))
    return [[int(a), int(b)] for a, b in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True)]


def solve_with_contact(self, demo, kp, local, frames, valid, objective, copt: ContactOptions, options):
    """(KeypointSolve, ContactTargets, Surfaces): contact targets, movable palm, object half-spaces."""
    sd, tips = self.side_spec, self.tip_indices
    surfaces = Surfaces(demo)
    palm = np.where(valid[:, None, None], frames, np.eye(4)) @ np.linalg.inv(sd.wrist)
    radii = np.array([sd.points[i].radius for i in tips])
    ct = contact_targets(surfaces, kp[:, [sd.points[i].keypoint for i in tips]], valid, palm, radii, copt.on, copt.off)
    idx = np.array(tips, dtype=np.int64)
    extra = (idx, np.full(len(tips), -1, dtype=np.int64), np.nan_to_num(ct.targets), ct.mask * copt.weight)
    free = copt.palm if ct.mask.any() else None  # no contact anywhere: the palm stays the human's
    kw = dict(options)
    # the stiff contact and half-space terms need more LM iterations: at the plain 30, 15-22 % of TACO's frames
    # stopped unconverged (allegro 115, dex3 105 of 135 converged; 127 and 133 at 100)
    kw.setdefault("max_iter", copt.max_iter)
    if free is not None:
        kw["palm"] = free
        kw["palm_weights"] = palm_weights(ct.mask, free, copt.ramp, copt.stiff)
    res = self.solve_keypoints(local, valid, objective=objective, extra_terms=extra, **kw)
    w_h = 100.0 * max(copt.weight, 1.0) * float(self.spec.retarget["penetration_weight"])
    every = np.arange(len(sd.points), dtype=np.int64)  # half-spaces keep every spec point's sphere out, tips and links
    r_all = np.array([p.radius for p in sd.points])
    planes: list[tuple] = []
    for _ in range(copt.passes):  # cutting planes: each pass adds the tangent planes at the points it reached
        reached = np.einsum("tij,tkj->tki", palm[:, :3, :3], res.points) + palm[:, None, :3, 3]
        c, n, active, gap = half_spaces(surfaces, reached, valid, palm, r_all, near=copt.near)
        sphere_gap = np.where(valid[:, None], gap - r_all, np.inf)
        far = np.where(ct.mask, sphere_gap[:, idx], -np.inf)
        if -np.min(sphere_gap, initial=0.0) <= copt.tolerance and np.max(far, initial=0.0) <= copt.touch:
            break  # no point sphere enters an object, and every contact tip touches, within the tolerance
        used = active.any(axis=0)  # a point near no object on any frame adds no plane (the kernel's cost is per plane)
        planes.append((every[used], c[:, used], n[:, used], active[:, used] * w_h))
        # the contact tips' own tangent planes, facing in: with the plane above, n . (p - c) = 0 two-sided (latest only)
        pull = (idx, c[:, idx], -n[:, idx], ct.mask * copt.weight * copt.surface_factor)
        h_idx, c, n, w = (np.concatenate(x, axis=-1 if k == 0 else 1) for k, x in enumerate(zip(*planes, pull, strict=True)))
        h = (h_idx.astype(np.int64), np.ascontiguousarray(c), np.ascontiguousarray(n), np.ascontiguousarray(w))
        res = self.solve_keypoints(local, valid, objective=objective, extra_terms=extra, half_space_terms=h, **kw)
    return res, ct, surfaces


def contact_metrics(self, res: KeypointSolve, frames, valid, ct: ContactTargets, surfaces: Surfaces) -> dict[str, Any]:
    """Contact numbers [m] (docs/embodiments/hands.md, "Contact-aware retargeting").

    ``contact_frames`` frames with a human tip in contact, ``contact_tips`` (frame, tip) pairs; over those pairs the
    robot tip sphere's distance to the surface (``tip_surface_*``, 0 when touching or inside) and to its contact target
    (``contact_err_*``); ``object_penetration_max_m`` the deepest any robot tip sphere enters an object on any valid frame
    (``object_penetration_mean_m`` over the contact pairs), ``points_penetration_max_m`` the same over every spec point's
    sphere (fingertips and the intermediate finger points); ``palm_offset_*`` how far the palm's wrist point moved from
    the human's, and the largest palm turn [rad]; ``contact_runs``: per finger the [start, end) frame runs in contact
    (what a physical replay needs to know when each finger should touch).
    """
    sd = self.side_spec
    palm = np.where(valid[:, None, None], frames, np.eye(4)) @ np.linalg.inv(sd.wrist)
    tips_demo = np.einsum("tij,tkj->tki", palm[:, :3, :3], res.tips) + palm[:, None, :3, 3]
    radii = np.array([sd.points[i].radius for i in self.tip_indices])
    gap = tip_gaps(surfaces, tips_demo, valid, radii)
    m = ct.mask & valid[:, None]
    dist = np.maximum(gap[m], 0.0)
    err = np.linalg.norm(res.tips - np.nan_to_num(ct.targets), axis=-1)[m]
    inside = np.maximum(-gap[valid & np.isfinite(gap).all(axis=1)], 0.0) if valid.any() else np.zeros(0)
    every = np.einsum("tij,tkj->tki", palm[:, :3, :3], res.points) + palm[:, None, :3, 3]
    g_all = tip_gaps(surfaces, every, valid, np.array([p.radius for p in sd.points]))
    links = np.maximum(-g_all[valid & np.isfinite(g_all).all(axis=1)], 0.0) if valid.any() else np.zeros(0)
    out: dict[str, Any] = {
        "contact_frames": int(m.any(axis=1).sum()),
        "contact_tips": int(m.sum()),
        "tip_surface_mean_m": float(dist.mean()) if dist.size else None,
        "tip_surface_max_m": float(dist.max()) if dist.size else None,
        "contact_err_mean_m": float(err.mean()) if err.size else None,
        "contact_err_max_m": float(err.max()) if err.size else None,
        "object_penetration_max_m": float(np.max(inside, initial=0.0)),
        "object_penetration_mean_m": float(np.maximum(-gap[m], 0.0).mean()) if m.any() else None,
        "points_penetration_max_m": float(np.max(links, initial=0.0)),
        "palm_offset_mean_m": 0.0,
        "palm_offset_max_m": 0.0,
        "palm_turn_max_rad": 0.0,
    }
    fingers = [sd.points[i].finger for i in self.tip_indices]
    out["contact_runs"] = {f: runs(m[:, j]) for j, f in enumerate(fingers)}
    if res.base is not None:
        c = sd.wrist[:3, 3]
        moved = np.linalg.norm(np.einsum("tij,j->ti", res.base[:, :3, :3], c) + res.base[:, :3, 3] - c, axis=1)[valid]
        cos = (np.trace(res.base[:, :3, :3], axis1=1, axis2=2)[valid] - 1.0) / 2.0
        out |= {
            "palm_offset_mean_m": float(moved.mean()) if moved.size else 0.0,
            "palm_offset_max_m": float(moved.max(initial=0.0)),
            "palm_turn_max_rad": float(np.arccos(np.clip(cos, -1.0, 1.0)).max(initial=0.0)),
        }
    return out
