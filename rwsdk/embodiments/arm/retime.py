"""Time-scaling ("retiming") of a grasp action where the joint velocity limits bind.

A human hand moves faster than some arms' joints allow: solved under the velocity limits
(:attr:`rwsdk.ik.IKOptions.dt`), the arm then lags behind its targets and those frames fail although
every target is in reach. Retiming slows the demo down there, never elsewhere and never speeds it up:

1. the joint speed each frame interval asks for is estimated from a solve *without* velocity limits
   (:func:`speed_ratios`: |dq| / (limit * dt), intervals whose two frames that solve reached);
2. a per-interval time-scale factor >= 1 (:func:`scale_factors`: the ratio over a headroom, smoothed by a
   moving maximum then a moving average, so it ramps in and out and stays >= the raw demand), at most
   ``start_scale`` in the first retimed solve; the rounds of the retiming loop grow it where frames still lag,
   never beyond the largest demand of the take (:func:`scale_cap`: what the velocity limits ask for, not a fixed
   number; a solve without velocity limits may jump between IK branches, whose demand overstates the need, hence
   the growth from a smaller start);
3. the source timeline is stretched by it and sampled uniformly again at (about) the original period
   (:func:`stretched_timeline`), so the velocity bound |dq| <= limit * dt of the IK is the joint limit; the
   period is never shorter than the source's mean period nor than 1 / ``max_fps`` (:func:`output_period`):
   slowing down never samples faster than the demo was recorded, and never above 240 fps by default;
4. the grasp action is resampled at the matching source times (:func:`resample_grasp`: positions linear,
   rotations slerp, closure linear, validity and segments carried over).

:func:`rwsdk.embodiments.arm.retime_solve.retime_solve` (what
:meth:`rwsdk.embodiments.arm.ArmEmbodiment.retarget_actions` runs with ``retime=True``) re-solves
with the velocity limits, grows the factors around frames that still lag, and records per trajectory
frame the source time it plays (``metadata["source_time"]``, [s] on the demo's clock) and the local
factor (``metadata["time_scale"]``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rwsdk.core.grasp import GraspAction
from rwsdk.core.resample import remap_segments
from rwsdk.core.validation import as_array, check_finite, check_timestamps
from rwsdk.errors import ValidationError


@dataclass(frozen=True)
class RetimeOptions:
    """How far and how smoothly a demo may be slowed down.

    Attributes:
        headroom: fraction of each joint's velocity limit the retimed motion aims at (0, 1]; below 1 leaves
            the IK room to track instead of riding the bound.
        max_scale: largest local time-scale factor (>= 1), or None (default): no fixed cap, the largest the
            velocity limits ask for anywhere in the take (:func:`scale_cap`).
        start_scale: cap (>= 1) of the factors of the first retimed solve; the rounds grow them from there.
        smooth_frames: width [frames] of the moving maximum and moving average smoothing the factors (>= 1).
        rounds: re-solves allowed after the first retimed one, each growing the factors around frames that
            still lag (>= 0); the loop stops early once nothing lags or every lagging stretch is at the cap.
        growth: factor (> 1) those rounds multiply the local time scale by.
        max_fps: highest frame rate [Hz] of a retimed trajectory (> 0); 240 by default, what video encoders and
            robot controllers commonly take. A retimed clock is sampled at :func:`output_period`.
    """

    headroom: float = 0.85
    max_scale: float | None = None
    start_scale: float = 4.0
    smooth_frames: int = 7
    rounds: int = 6
    growth: float = 1.5
    max_fps: float = 240.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.headroom) and 0.0 < self.headroom <= 1.0):
            raise ValidationError("RetimeOptions.headroom", "a number in (0, 1]", repr(self.headroom))
        if self.max_scale is not None and not (_number(self.max_scale) and self.max_scale >= 1.0):
            raise ValidationError("RetimeOptions.max_scale", "None or a finite number >= 1", repr(self.max_scale))
        if not (_number(self.start_scale) and self.start_scale >= 1.0):
            raise ValidationError("RetimeOptions.start_scale", "a finite number >= 1", repr(self.start_scale))
        if self.smooth_frames < 1 or self.rounds < 0:
            raise ValidationError("RetimeOptions", "smooth_frames >= 1 and rounds >= 0", repr(self))
        if not (np.isfinite(self.growth) and self.growth > 1.0):
            raise ValidationError("RetimeOptions.growth", "a finite number > 1", repr(self.growth))
        if isinstance(self.max_fps, bool) or not (np.isfinite(self.max_fps) and self.max_fps > 0.0):
            raise ValidationError("RetimeOptions.max_fps", "a finite frame rate > 0 [Hz]", repr(self.max_fps))


def _number(x: object) -> bool:
    """A finite real number (not a bool)."""
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool) and bool(np.isfinite(x))


def speed_ratios(
    q: NDArray[np.float64], t: NDArray[np.float64], velocity_limit: NDArray[np.float64], reached: NDArray[np.bool_]
) -> NDArray[np.float64]:  # fmt: skip
    """(T-1,) largest joint speed over its limit per frame interval: max_j |q[k+1, j] - q[k, j]| / (v_j (t[k+1] - t[k])).

    Args:
        q: (T, n) joint positions [rad or m] of a solve without velocity limits.
        t: (T,) [s] strictly increasing.
        velocity_limit: (n,) [rad/s or m/s], positive (inf: that joint is not limited).
        reached: (T,) bool, frames that solve reached; an interval touching another frame gets 0 (its target
            is out of reach or not given: slowing down cannot help there).

    Raises:
        ValidationError: shapes, non-finite q, NaN or non-positive limits, timestamps not strictly increasing.
    """
    t = as_array("speed_ratios.t", t, (None,))
    check_timestamps("speed_ratios.t", t)
    q = as_array("speed_ratios.q", q, (None, None), n=len(t))
    check_finite("speed_ratios.q", q)
    v = as_array("speed_ratios.velocity_limit", velocity_limit, (q.shape[1],))
    if np.isnan(v).any() or (v <= 0).any():
        raise ValidationError("speed_ratios.velocity_limit", "positive limits (inf: unlimited)", repr(v))
    ok = as_array("speed_ratios.reached", reached, (None,), bool, n=len(t))
    ratio = (np.abs(np.diff(q, axis=0)) / (v * np.diff(t)[:, None])).max(axis=1, initial=0.0)
    return np.where(ok[1:] & ok[:-1], ratio, 0.0)


def scale_cap(ratio: NDArray[np.float64], options: RetimeOptions) -> float:
    """The largest factor a retimed solve may use: ``options.max_scale`` when set, else the largest demand of
    the take, max(ratio) / headroom (>= 1): slowing any stretch more than the fastest one asks for is never needed
    by the velocity limits. ``ratio`` (K,) as from :func:`speed_ratios`."""
    if options.max_scale is not None:
        return float(options.max_scale)
    ratio = as_array("scale_cap.ratio", ratio, (None,))
    return max(1.0, float(ratio.max(initial=0.0)) / options.headroom)


def scale_factors(ratio: NDArray[np.float64], options: RetimeOptions, cap: float | None = None) -> NDArray[np.float64]:
    """(K,) smooth time-scale factors in [1, cap] from speed ratios (K,) (see :func:`speed_ratios`).

    The raw factor is ratio / headroom; a moving maximum then a moving average of the same width keep the
    result >= the raw factor (capped at ``cap``) while ramping it in and out. ``cap`` defaults to
    min(``start_scale``, :func:`scale_cap`): the factors of the first retimed solve.

    Raises:
        ValidationError: a ratio is negative or not finite.
    """
    ratio = as_array("scale_factors.ratio", ratio, (None,))
    if not (np.isfinite(ratio).all() and (ratio >= 0).all()):
        raise ValidationError("scale_factors.ratio", "finite speed ratios >= 0", repr(ratio[~(ratio >= 0)][:3]))
    if cap is None:
        cap = min(options.start_scale, scale_cap(ratio, options))
    raw = np.clip(ratio / options.headroom, 1.0, cap)
    if raw.size == 0 or (raw <= 1.0).all():
        return raw
    w = options.smooth_frames
    return np.clip(moving(moving(raw, w, np.max), w, np.mean), 1.0, cap)


def moving(x: NDArray[np.float64], width: int, reduce: Callable[..., NDArray[np.float64]]) -> NDArray[np.float64]:
    """(K,) ``reduce`` (np.max, np.mean) over a centred window of ``width`` frames of x (K,), edges repeated."""
    pad = np.pad(x, (width // 2, width - 1 - width // 2), mode="edge")
    return reduce(np.lib.stride_tricks.sliding_window_view(pad, width), axis=1)


def output_period(t: NDArray[np.float64], dt: float, max_fps: float) -> float:
    """Frame period [s] a retimed clock aims at: the IK's ``dt``, but never shorter than the source's mean period
    ``(t[-1] - t[0]) / (T - 1)`` nor than ``1 / max_fps``.

    The velocity limits ask for more time (a stretch), never for denser samples: a retimed trajectory has at
    most about ``stretch`` times the source's frames, and at most ``max_fps`` frames per second (a source whose
    median step is far below its mean, such as two merged camera streams, would otherwise be resampled at the
    short step: thousands of frames per second).

    Args:
        t: (T,) source timestamps [s], strictly increasing, T >= 2.
        dt: the IK's frame period [s] (> 0).
        max_fps: the highest output rate [Hz] (> 0).
    """
    mean = float(t[-1] - t[0]) / (len(t) - 1)
    return max(float(dt), mean, 1.0 / float(max_fps))


def stretched_timeline(
    t: NDArray[np.float64], scale: NDArray[np.float64], period: float, min_period: float = 0.0
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:  # fmt: skip
    """Stretch interval k of ``t`` by ``scale[k]`` and sample the new clock uniformly.

    Each maximal run of stretched intervals has its extra time rounded up to whole periods, so on a uniform
    source the samples outside the runs fall on source frames again.

    Args:
        t: (T,) source timestamps [s], strictly increasing.
        scale: (T-1,) factors >= 1.
        period: target frame period [s] of the new clock (the IK's ``dt``).
        min_period: the new period is never below this [s] (``1 / max_fps``): where the whole frames that fit
            at ``period`` would give a shorter one, fewer frames are taken.

    Returns:
        (new_t (M,), source_t (M,), new period [s]: <= ``period`` unless ``min_period`` binds, >= ``min_period``):
        the new clock starts at t[0], ends at the stretched end, and source_t[j] is the source time sample j
        plays (non-decreasing, t[0]..t[-1]).

    Raises:
        ValidationError: bad timestamps, a factor < 1 or not finite, a shape mismatch, a non-positive period.
    """
    t = as_array("stretched_timeline.t", t, (None,))
    check_timestamps("stretched_timeline.t", t)
    if len(t) < 2:
        raise ValidationError("stretched_timeline.t", "at least 2 frames", f"{len(t)} frames")
    scale = as_array("stretched_timeline.scale", scale, (len(t) - 1,))
    if not (np.isfinite(scale).all() and (scale >= 1.0).all()):
        raise ValidationError("stretched_timeline.scale", "finite factors >= 1 (retiming never compresses)", repr(scale.min()))
    if not (np.isfinite(period) and period > 0):
        raise ValidationError("stretched_timeline.period", "a positive frame period [s]", repr(period))
    extra = (scale - 1.0) * np.diff(t)
    stretched = scale > 1.0
    edges = np.flatnonzero(np.diff(np.r_[0, stretched.astype(int), 0]))
    for a, b in zip(edges[::2], edges[1::2], strict=True):  # runs [a, b) of stretched intervals
        total = extra[a:b].sum()
        extra[a:b] *= np.ceil(total / period - 1e-9) * period / total
    tau = t[0] + np.r_[0.0, np.cumsum(np.diff(t) + extra)]
    steps = int(np.ceil((tau[-1] - t[0]) / period - 1e-9))
    if min_period > 0.0:  # whole periods of at least min_period only
        steps = min(steps, max(1, int(np.floor((tau[-1] - t[0]) / min_period))))
    frames = steps + 1
    new_t = np.linspace(t[0], tau[-1], frames)
    new_period = float((tau[-1] - t[0]) / (frames - 1))
    return new_t, np.clip(np.interp(new_t, tau, t), t[0], t[-1]), new_period


def resample_grasp(grasp: GraspAction, new_t: NDArray[np.float64], source_t: NDArray[np.float64]) -> GraspAction:
    """``grasp`` played at source times ``source_t`` (M,) [s], stamped ``new_t`` (M,) [s].

    Positions interpolate linearly and rotations by slerp between the valid source frames around each
    sample; closure interpolates linearly; gesture is the source frame at or before the sample. A sample is
    valid when both source frames around it are (or it falls on a valid one). Segments map to the samples
    whose source time lies in them.

    Raises:
        ValidationError: shapes, non-finite or non-monotone times, source times outside the grasp's clock.
    """
    from scipy.spatial.transform import Rotation, Slerp

    t = grasp.timestamps
    new_t = as_array("resample_grasp.new_t", new_t, (None,))
    check_timestamps("resample_grasp.new_t", new_t)
    s = as_array("resample_grasp.source_t", source_t, (None,), n=len(new_t))
    check_finite("resample_grasp.source_t", s)
    if (np.diff(s) < 0).any() or s[0] < t[0] - 1e-9 or s[-1] > t[-1] + 1e-9:
        raise ValidationError("resample_grasp.source_t", f"non-decreasing times in [{t[0]}, {t[-1]}] s", repr(s[[0, -1]]))
    lo = np.clip(np.searchsorted(t, s, side="right") - 1, 0, len(t) - 1)
    hi = np.minimum(lo + 1, len(t) - 1)
    on_frame = np.isclose(s, t[lo], rtol=0.0, atol=1e-9)
    src_valid = np.asarray(grasp.valid, bool)
    valid = src_valid[lo] & (src_valid[hi] | on_frame)
    poses = np.full((len(s), 4, 4), np.nan)
    idx = np.flatnonzero(src_valid)
    tv = t[idx]
    if idx.size:
        sv = np.clip(s, tv[0], tv[-1])
        poses[:, 3] = (0.0, 0.0, 0.0, 1.0)
        poses[:, :3, 3] = np.stack([np.interp(sv, tv, grasp.ee_poses[idx, i, 3]) for i in range(3)], axis=1)
        if idx.size > 1:
            rot = Slerp(tv, Rotation.from_matrix(grasp.ee_poses[idx, :3, :3]))(sv)
        else:
            rot = Rotation.from_matrix(np.repeat(grasp.ee_poses[idx, :3, :3], len(s), axis=0))
        poses[:, :3, :3] = rot.as_matrix()
        closure = np.clip(np.interp(sv, tv, grasp.closure[idx]), 0.0, 1.0)
    else:
        closure = np.zeros(len(s))
    poses[~valid] = np.nan
    return GraspAction(
        side=grasp.side, timestamps=new_t, ee_poses=poses, closure=closure, gesture=np.asarray(grasp.gesture)[lo], valid=valid,
        segments=remap_segments(grasp.segments, t, s), frame=grasp.frame,
        metadata=dict(grasp.metadata),
    )  # fmt: skip


def interval_scale(t: NDArray[np.float64], scale: NDArray[np.float64], source_t: NDArray[np.float64]) -> NDArray[np.float64]:
    """(M,) the factor of the source interval each source time ``source_t`` (M,) falls in (t (T,), scale (T-1,))."""
    k = np.clip(np.searchsorted(t, source_t, side="right") - 1, 0, len(scale) - 1)
    return scale[k]
