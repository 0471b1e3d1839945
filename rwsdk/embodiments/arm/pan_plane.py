"""Reduced orientation task of 5-DoF "pan-plane" arms: the TCP targets such an arm can realise.

A 5-DoF arm made of a pan joint (vertical axis), a planar chain of parallel flex joints (shoulder lift,
elbow, wrist flex) and a roll joint about the approach axis (e.g. the SO-100) reaches any position in
its workspace, but only with an approach axis (TCP z) lying in the arm's plane: the vertical plane that
contains the pan axis direction and, at a fixed offset ``d`` from the pan axis (0 when the flex chain is
centred on it), the roll axis. The roll about that approach (the closing axis, TCP y) is free. The TCP may
sit off the roll axis (a fixed + moving jaw gripper's grasp centre is beside it): the plane then goes
through the roll axis point beside the target, found by a short fixed-point iteration.

:func:`project_targets` replaces each TCP target's orientation by the nearest realisable one and keeps
its position: approach ``a`` -> ``a'`` = ``a`` with its component along the plane normal removed,
closing ``c`` -> ``c'`` = ``c`` with its component along ``a'`` removed; the rotation between the two
(``projection_angle``) is the part of the human's orientation the arm cannot follow, reported per frame.
(Turning the target about the vertical instead would keep a held object upright, but it jumps by up to
180 degrees where the human's approach leans across the plane: the wrist cannot follow that.)
A full 6-D pose task on the projected targets then converges wherever the position is in reach, instead
of trading centimetres of position for an orientation no configuration has.

The plane geometry comes from the model (:func:`pan_plane_geometry`): the pan axis is the first chain
joint's axis, the offset ``d`` is the TCP's distance from it along the first flex axis at ``q_ref``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import rotation_angle
from rwsdk.errors import ValidationError

if TYPE_CHECKING:
    from rwsdk.kinematics import RobotModel

_EPS = 1e-9
ROLL_POINT_ITERATIONS = 8  # fixed-point steps locating the roll axis beside an off-axis TCP (converges in ~4)


@dataclass(frozen=True)
class PanPlane:
    """The pan axis of a pan-plane arm in the canonical frame.

    Attributes:
        origin: (3,) [m] a point on the pan axis.
        axis: (3,) unit pan axis direction.
        offset: [m] signed distance of the arm's plane from the pan axis (along ``side``).
        side: +1 / -1, which of the two tangent planes through a target the arm uses (from ``q_ref``).
        roll_point: (3,) [m] the foot of the TCP on the roll axis, in the TCP frame (zero when the TCP is on it).
    """

    origin: NDArray[np.float64]
    axis: NDArray[np.float64]
    offset: float
    side: float
    roll_point: NDArray[np.float64]

    def normal(self, p: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """(3,) unit normal of the arm's plane through target position ``p`` (3,) [m]; None when ``p`` is
        within ``|offset|`` of the pan axis (no plane at that offset contains it)."""
        h = p - self.origin
        h = h - (h @ self.axis) * self.axis
        rho = float(np.linalg.norm(h))
        if rho <= abs(self.offset) + _EPS:
            return None
        h /= rho
        s = self.offset / rho
        return s * h + self.side * np.sqrt(1.0 - s * s) * np.cross(self.axis, h)


def _rotation(axis: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    """(3, 3) rotation by ``angle`` [rad] about unit ``axis`` (3,) (Rodrigues)."""
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


def _joint_axes(model: RobotModel, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(m, 3) joint origins [m] and (m, 3) unit axes in the canonical frame of the model's chain at ``q``."""
    c = model.chain
    T = np.eye(4)
    origins, axes = [], []
    for j in range(len(c.types)):
        T = T @ c.placements[j]
        origins.append(T[:3, 3].copy())
        axes.append(T[:3, :3] @ c.axes[j])
        step = np.eye(4)
        if c.types[j] == 0:
            step[:3, :3] = _rotation(c.axes[j], float(q[c.q_index[j]]))
        else:
            step[:3, 3] = c.axes[j] * float(q[c.q_index[j]])
        T = T @ step
    return np.array(origins), np.array(axes)


def pan_plane_geometry(model: RobotModel, q_ref: NDArray[np.float64], where: str) -> PanPlane:
    """The pan-plane geometry of ``model`` from its kinematic chain at ``q_ref`` (n,) [rad].

    Checks the structure it relies on: 5 revolute chain joints, the 2nd-4th parallel to each other and
    perpendicular to the 1st (pan), the 5th (roll) along the TCP z axis.

    Raises:
        ValidationError: the chain does not have that structure (``where`` names the spec key).
    """
    c = model.chain
    origins, axes = _joint_axes(model, q_ref)
    tcp = model.fk(q_ref)
    problems = []
    if len(c.types) != 5 or (np.asarray(c.types) != 0).any():
        problems.append(f"{len(c.types)} chain joints (types {list(map(int, c.types))}), not 5 revolute")
    else:
        flex = axes[1:4]
        if np.abs(np.abs(flex @ flex[0]) - 1.0).max() > 1e-6:
            problems.append("the 2nd-4th joint axes are not parallel")
        if abs(flex[0] @ axes[0]) > 1e-6:
            problems.append("the 2nd joint axis is not perpendicular to the 1st (pan)")
        if abs(abs(axes[4] @ tcp[:3, 2]) - 1.0) > 1e-6:
            problems.append("the 5th joint axis (roll) is not along the TCP z (approach) axis")
    if problems:
        raise ValidationError(where, "a pan + 3 parallel flex + roll chain (5 DoF)", "; ".join(problems))
    axis = axes[0] / np.linalg.norm(axes[0])
    n_ref = axes[1] / np.linalg.norm(axes[1])
    roll = axes[4] / np.linalg.norm(axes[4])
    d = origins[4] - tcp[:3, 3]
    foot = d - (d @ roll) * roll  # TCP -> nearest point of the roll axis, canonical frame
    wrist = tcp[:3, 3] + foot
    offset = float((wrist - origins[0]) @ n_ref)
    roll_point = tcp[:3, :3].T @ foot
    geom = PanPlane(origins[0], axis, offset, 1.0, roll_point)
    probe = geom.normal(wrist)
    if probe is not None and abs(offset) > _EPS and abs(abs(probe @ n_ref) - 1.0) > 1e-6:
        geom = PanPlane(origins[0], axis, offset, -1.0, roll_point)
    return geom


def project_targets(
    targets: NDArray[np.float64], valid: NDArray[np.bool_], geom: PanPlane, anchor: int | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Realisable TCP targets and the angle dropped per frame.

    Args:
        targets: (T, 4, 4) TCP targets in the canonical frame (NaN allowed where not ``valid``).
        valid: (T,) bool frames to project; the others are returned unchanged with angle NaN.
        geom: the arm's :class:`PanPlane`.
        anchor: None: each frame gets its nearest realisable orientation. A frame index (the grasp): the
            anchor gets its nearest realisable orientation ``R_a' = R_a D``; every frame ``k`` gets
            ``R_k D`` (the same correction in the TCP frame) turned about the vertical pan axis by the
            smallest angle that brings its approach into the arm's plane. A human hand that only turns about
            the vertical after the grasp then gives TCP orientations that differ by turns about the vertical:
            a held object stays upright. Targets the arm can realise are returned unchanged either way.

    Returns:
        projected (T, 4, 4) and projection_angle (T,) [rad], the geodesic angle between the target's
        orientation and the projected one. A target on the pan axis (within ``|offset|``) or with an
        approach along the plane normal has no defined projection: it keeps its orientation (the IK then
        reports the frame as not converged, angle NaN).
    """
    out = np.array(targets, dtype=float, copy=True)
    angle = np.full(len(out), np.nan)
    idx = np.flatnonzero(valid)

    def store(k: int, Rp: NDArray[np.float64] | None) -> None:
        if Rp is not None:
            R = out[k, :3, :3]
            angle[k] = float(rotation_angle(R.T @ Rp))
            out[k, :3, :3] = Rp

    Ra = None if anchor is None else _fixed_point(out[anchor, :3, :3], out[anchor, :3, 3], geom, _project)
    if anchor is None or Ra is None:  # no anchor, or one on the pan axis: the nearest orientation frame by frame
        for k in idx:
            store(int(k), _fixed_point(out[k, :3, :3], out[k, :3, 3], geom, _project))
        return out, angle
    D = out[anchor, :3, :3].T @ Ra
    for order in (idx[idx >= anchor], idx[idx < anchor][::-1]):  # outwards from the anchor: each turn continues
        ref = Ra  # its neighbour's, so the approach never flips to the other side of the pan axis
        for k in order:
            Rp = _fixed_point(out[k, :3, :3] @ D, out[k, :3, 3], geom, functools.partial(_turn, ref=ref))
            store(int(k), Rp)
            ref = ref if Rp is None else Rp
    return out, angle


def _normal(Rp: NDArray[np.float64], p: NDArray[np.float64], geom: PanPlane) -> NDArray[np.float64] | None:
    """The arm's plane normal at the roll axis point of TCP pose (Rp (3, 3), p (3,)); None on the pan axis."""
    return geom.normal(p + Rp @ geom.roll_point)


def _fixed_point(
    R: NDArray[np.float64], p: NDArray[np.float64], geom: PanPlane, rule: Callable[..., NDArray[np.float64] | None]
) -> NDArray[np.float64] | None:
    """``rule(R, n, u)`` applied with the plane normal ``n`` at the roll axis point of the result, which depends on
    the result when the TCP is off the roll axis: a few fixed-point steps. None when a step has no plane."""
    Rp = R
    for _ in range(ROLL_POINT_ITERATIONS if np.any(geom.roll_point) else 1):
        n = _normal(Rp, p, geom)
        step = None if n is None else rule(R, n, geom.axis)
        if step is None:
            return None
        Rp = step
    return Rp


def _turn(
    R: NDArray[np.float64], n: NDArray[np.float64], u: NDArray[np.float64], ref: NDArray[np.float64] | None = None
) -> NDArray[np.float64]:
    """``R`` (3, 3) turned about ``u`` until its approach lies in the plane of normal ``n``: of the two turns
    (approach on either side of the pan axis direction) the one nearest ``ref`` (3, 3), else the smaller one."""
    a = R[:, 2] - (R[:, 2] @ u) * u
    if np.linalg.norm(a) < 1e-9:  # straight along the pan axis: in every plane already
        return R
    e = np.cross(u, n)
    options = [_rotation(u, float(np.arctan2(np.cross(a, d) @ u, a @ d))) @ R for d in (e, -e)]
    if ref is None:
        return max(options, key=lambda M: float(np.trace(M.T @ R)))
    return max(options, key=lambda M: float(np.trace(M.T @ ref)))


def _with_approach(R: NDArray[np.float64], a: NDArray[np.float64], n: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation with approach (z) ``a`` (3,) unit and the closing axis (y) nearest ``R``'s."""
    c = R[:, 1] - (R[:, 1] @ a) * a
    if np.linalg.norm(c) < 1e-6:  # the closing axis was along the new approach: any roll; take the plane normal
        c = n if R[:, 1] @ n >= 0 else -n
    c /= np.linalg.norm(c)
    return np.column_stack([np.cross(c, a), c, a])


def _project(R: NDArray[np.float64], n: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """``R`` (3, 3) with its approach (z) moved into the plane of normal ``n`` and its closing axis (y) kept
    as close as possible; None when the approach is along ``n``."""
    a = R[:, 2] - (R[:, 2] @ n) * n
    if np.linalg.norm(a) < 1e-6:
        return None
    return _with_approach(R, a / np.linalg.norm(a), n)
