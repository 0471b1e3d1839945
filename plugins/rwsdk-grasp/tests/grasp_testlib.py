"""Helpers shared by the rwsdk-grasp tests (not a conftest, so it cannot clash with the core's)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

import rwsdk
from rwsdk.synthetic import generate_pick_and_place


def rotation_steps(P: np.ndarray) -> np.ndarray:
    """(T-1,) rotation angle [rad] between consecutive poses (T, 4, 4)."""
    return Rotation.from_matrix(np.swapaxes(P[:-1, :3, :3], 1, 2) @ P[1:, :3, :3]).magnitude()


def position_steps(P: np.ndarray) -> np.ndarray:
    """(T-1,) distance [m] between consecutive pose origins."""
    return np.linalg.norm(np.diff(P[:, :3, 3], axis=0), axis=1)


def phase_truth(demo: rwsdk.HOIDemo) -> np.ndarray:
    """Per-frame gesture truth of a synthetic demo: 0 on open-hand phases (reach, retreat), the
    demo's grasp class during the hold, -1 while the fingers close or open (ambiguous)."""
    b, t = demo.provenance["phase_bounds_s"], demo.timestamps
    truth = np.full(demo.num_frames, -1)
    truth[t < b[1]] = 0
    truth[t >= b[4]] = 0
    truth[(t >= b[2]) & (t < b[3])] = rwsdk.GESTURES.index(demo.provenance["gesture"])
    return truth


def canonical(seed: int = 0, **kw) -> rwsdk.HOIDemo:
    return rwsdk.canonicalize(generate_pick_and_place(seed, **kw))[0]
