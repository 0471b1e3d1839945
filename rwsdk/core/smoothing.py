"""SE(3) smoothing of gripper poses before IK: a Savitzky-Golay filter on the Lie algebra.

Hand-derived gripper poses jitter (keypoint noise becomes orientation noise of the palm frame: on the bundled TACO
take the target turns at 1-2 rad/s while the held roller turns at about 0.4 rad/s). A joint-velocity-limited IK
cannot follow that jitter and the arm lags behind reachable targets. :func:`smooth_poses` removes it:

- positions: a Savitzky-Golay filter (:func:`scipy.signal.savgol_coeffs`, polynomial ``order`` over ``window_s``);
- rotations: the same weights applied on the tangent space at each frame, ``R'_k = R_k exp(sum_j c_j log(R_k^T
  R_{k+j}))`` (a local log map, so no unwrapping and no +-pi jumps; exact for a constant angular velocity).

The filter is centred (offline, zero phase): it adds no lag. Measured on synthetic motions (a sine in position
and in rotation, 30 fps; the lag is the cross-correlation peak, which reads 2.96-3.00 frames on a copy delayed by a
known 3 frames): 0.00 frames at 0.5-3 Hz, where a causal moving average over the same 13 frames lags 6 frames
(200 ms). What it costs is amplitude: with the default 0.4 s window the gain is 0.999 at 0.5 Hz, 0.989 at 1 Hz,
0.86 at 2 Hz, 0.49 at 3 Hz (hand reaches and carries are below 1-2 Hz; keypoint jitter is above). Near the ends of a valid run the
window slides inwards (scipy's ``mode="interp"``); runs shorter than the window use the longest odd window that
fits (order + 2 at least), shorter runs and invalid frames are left as they are. The window is given in seconds
and turned into frames by the median frame period, so a retimed or resampled clock filters the same motion alike.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.signal import savgol_coeffs
from scipy.spatial.transform import Rotation

from rwsdk.conventions import make_pose
from rwsdk.core.grasp import GraspAction
from rwsdk.errors import ValidationError


@dataclass(frozen=True)
class PoseFilter:
    """A Savitzky-Golay filter of SE(3) poses (:mod:`rwsdk.core.smoothing`).

    Attributes:
        window_s: window length [s] (> 0); turned into an odd number of frames >= ``order + 2`` by the median period.
        order: polynomial order (>= 1; 2 keeps accelerations, so reaches and turns keep their shape).
    """

    window_s: float = 0.4
    order: int = 2

    def __post_init__(self) -> None:
        if isinstance(self.window_s, bool) or not (np.isfinite(self.window_s) and self.window_s > 0):
            raise ValidationError("PoseFilter.window_s", "a finite window > 0 [s]", repr(self.window_s))
        if isinstance(self.order, bool) or not isinstance(self.order, (int, np.integer)) or self.order < 1:
            raise ValidationError("PoseFilter.order", "an integer >= 1", repr(self.order))

    def frames(self, timestamps: NDArray[np.float64]) -> int:
        """The window [frames] on the clock ``timestamps`` (T,) [s]: odd, >= order + 2."""
        t = np.asarray(timestamps, float)
        dt = float(np.median(np.diff(t))) if len(t) > 1 else self.window_s
        w = max(round(self.window_s / dt), self.order + 2)
        return w if w % 2 else w + 1

    def describe(self, timestamps: NDArray[np.float64]) -> dict[str, Any]:
        """JSON-ready record of the filter on ``timestamps`` (what trajectories and reports carry as ``filter``)."""
        return {"name": "savgol_se3", "window_s": float(self.window_s), "order": int(self.order),
                "window_frames": self.frames(timestamps), "lag_frames": 0}  # fmt: skip


def _runs(valid: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """[start, end) of each run of True in ``valid``."""
    from rwsdk.core.runs import true_runs

    return true_runs(valid)


def _smooth_run(P: NDArray[np.float64], window: int, order: int) -> NDArray[np.float64]:
    """Savitzky-Golay of one run of finite poses (L, 4, 4), ``order + 2 <= window <= L``, window odd."""
    L = len(P)
    table = np.stack([savgol_coeffs(window, order, pos=p, use="dot") for p in range(window)])  # (window, window)
    k = np.arange(L)
    start = np.clip(k - window // 2, 0, L - window)
    idx = start[:, None] + np.arange(window)  # (L, window) frames each output uses
    c = table[k - start]  # (L, window) their weights
    p = np.einsum("kj,kji->ki", c, P[idx, :3, 3])
    R = P[:, :3, :3]
    rel = np.einsum("kba,kjbc->kjac", R, R[idx])  # R_k^T R_{k+j}
    log = Rotation.from_matrix(rel.reshape(-1, 3, 3)).as_rotvec().reshape(L, window, 3)
    delta = Rotation.from_rotvec(np.einsum("kj,kji->ki", c, log)).as_matrix()
    return make_pose(R @ delta, p)


def smooth_poses(
    poses: NDArray[np.float64], valid: NDArray[np.bool_], timestamps: NDArray[np.float64], pose_filter: PoseFilter
) -> NDArray[np.float64]:  # fmt: skip
    """``poses`` (T, 4, 4) smoothed by ``pose_filter`` over each run of ``valid`` (T,) frames on ``timestamps`` (T,) [s].

    Invalid frames come back unchanged (NaN stays NaN); each valid run is filtered on its own, so a tracking gap is
    never bridged.
    """
    P = np.asarray(poses, float)
    valid = np.asarray(valid, bool)
    if P.ndim != 3 or P.shape[1:] != (4, 4) or valid.shape != (len(P),) or np.shape(timestamps) != (len(P),):
        raise ValidationError("smooth_poses", "poses (T, 4, 4), valid (T,), timestamps (T,)", f"{P.shape}, {valid.shape}")
    out = P.copy()
    window = pose_filter.frames(timestamps)
    for a, b in _runs(valid):
        w = min(window, b - a if (b - a) % 2 else b - a - 1)
        if w >= pose_filter.order + 2:
            out[a:b] = _smooth_run(P[a:b], w, pose_filter.order)
    return out


def smooth_grasp(grasp: GraspAction, pose_filter: PoseFilter) -> tuple[GraspAction, dict[str, Any]]:
    """``grasp`` with its gripper poses smoothed (:func:`smooth_poses`; closure, validity, segments and metadata
    unchanged), and the record of what was done: :meth:`PoseFilter.describe` plus how far it moved the targets
    (``max_shift_m``, ``max_turn_rad``: the largest position / rotation change of a valid frame; None without one)."""
    valid = np.asarray(grasp.valid, bool)
    poses = smooth_poses(grasp.ee_poses, valid, grasp.timestamps, pose_filter)
    info: dict[str, Any] = {**pose_filter.describe(grasp.timestamps), "max_shift_m": None, "max_turn_rad": None}
    if valid.any():
        A, B = grasp.ee_poses[valid], poses[valid]
        turn = Rotation.from_matrix(np.swapaxes(A[:, :3, :3], 1, 2) @ B[:, :3, :3]).magnitude()
        info.update(max_shift_m=float(np.linalg.norm(A[:, :3, 3] - B[:, :3, 3], axis=1).max()), max_turn_rad=float(turn.max()))
    return dataclasses.replace(grasp, ee_poses=poses), info
