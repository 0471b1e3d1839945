"""Small, real-shaped demos built in memory for the core tests (imported by test modules)."""

from __future__ import annotations

import numpy as np

import rwsdk
from rwsdk.conventions import make_pose


def random_rotation(rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    """Uniform random rotations via normalised Gaussian quaternions (w, x, y, z)."""
    q = rng.normal(size=(n or 1, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    R = rwsdk.conventions.quat_wxyz_to_matrix(q)
    return R if n else R[0]


def make_demo(rng: np.random.Generator, T: int = 40, with_object: bool = True, side: str = "right") -> rwsdk.HOIDemo:
    """A hand moving towards an object that sits still, then both move together."""
    t = np.arange(T) / 30.0
    obj_p = np.array([0.4, 0.3, 0.05]) + rng.normal(scale=0.01, size=3)
    start = obj_p + np.array([-0.3, -0.25, 0.15])
    alpha = np.clip(np.linspace(0, 1.4, T), 0, 1)[:, None]
    wrist = start + alpha * (obj_p - start)
    shape = rng.normal(scale=0.04, size=(21, 3))
    shape[0] = 0
    kp = wrist[:, None, :] + shape[None]
    hands = (rwsdk.HandTrack(side, t, kp, wrist_pose=make_pose(np.eye(3), wrist)),)
    objects = ()
    if with_object:
        poses = np.tile(make_pose(random_rotation(rng), obj_p), (T, 1, 1))
        objects = (rwsdk.ObjectTrack("box", t, poses, tags=("box",)),)
    return rwsdk.HOIDemo(t, hands, objects, provenance={"source": "test"})
