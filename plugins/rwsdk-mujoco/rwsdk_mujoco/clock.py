"""Which demo frame each trajectory frame plays: shared by the replay (:mod:`rwsdk_mujoco.simulator`) and the video
(:mod:`rwsdk_mujoco.render`), below both so neither imports the other for it."""

from __future__ import annotations

from typing import Any

import numpy as np

from rwsdk.errors import ValidationError


def source_frames(trajectory: Any, demo: Any) -> np.ndarray:
    """(T,) int: the demo frame each trajectory frame plays.

    A retimed trajectory (:mod:`rwsdk.embodiments.arm.retime`) has more frames than the demo and records in
    ``metadata["source_time"]`` (T,) [s] the demo time of each; a frame plays the demo frame at or before it.
    Without it, frame k plays demo frame k and the lengths must match.

    Raises:
        ValidationError: the lengths differ without a source time, or the source times are not (T,) finite,
            non-decreasing and inside the demo's clock.
    """
    n, m = trajectory.num_frames, demo.num_frames
    src = (getattr(trajectory, "metadata", None) or {}).get("source_time")
    if src is None:
        if n != m:
            raise ValidationError("MujocoSimulator.replay(demo)", f"{n} demo frames (the trajectory's)", str(m))
        return np.arange(n)
    s, t = np.asarray(src, float), np.asarray(demo.timestamps, float)
    eps = 1e-6 * max(1.0, float(t[-1] - t[0]))
    if s.shape != (n,) or not np.isfinite(s).all() or (np.diff(s) < 0).any() or s[0] < t[0] - eps or s[-1] > t[-1] + eps:
        raise ValidationError(
            "trajectory.metadata['source_time']",
            f"({n},) finite non-decreasing demo times in [{t[0]:.6g}, {t[-1]:.6g}] s",
            f"shape {s.shape}" if s.shape != (n,) else f"[{s.min():.6g}, {s.max():.6g}] s",
        )
    return np.clip(np.searchsorted(t, s + eps, side="right") - 1, 0, m - 1)
