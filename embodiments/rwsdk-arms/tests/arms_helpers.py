"""Helpers shared by the rwsdk-arms tests: the shipped robots, cached embodiments, poses and joint paths."""

from __future__ import annotations

import functools
import itertools

import numpy as np

import rwsdk
from rwsdk.embodiments.arm import ArmEmbodiment
from rwsdk_arms import load_embodiment, robot_ids

ROBOTS = robot_ids()


@functools.cache
def embodiment(robot_id: str) -> ArmEmbodiment:
    """One embodiment per robot per test session (its model loads on first use)."""
    return load_embodiment(robot_id)


def down_pose(p: np.ndarray, yaw: float = 0.0) -> np.ndarray:
    """(4, 4) grasp pose at p [m] approaching straight down (z = -Z); closing axis y = Rz(yaw) X."""
    c, s = np.cos(yaw), np.sin(yaw)
    y = np.array([c, s, 0.0])
    z = np.array([0.0, 0.0, -1.0])
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = np.cross(y, z), y, z, p
    return T


def smooth_joint_path(
    arm: ArmEmbodiment, rng: np.random.Generator, frames: int = 60, dt: float = 1 / 30, spread: float = 0.3
) -> np.ndarray:
    """(frames, n) joint path through 4 random in-limit, collision-free configurations near home.

    Cosine blending between waypoints; scaled so no joint exceeds half its velocity limit at ``dt``.
    """
    m = arm.model
    home = arm.spec.home
    way = [home + rng.normal(scale=spread * 0.3, size=m.nq)]
    while len(way) < 4:
        q = np.clip(home + rng.normal(scale=spread, size=m.nq), m.lower + 0.05, m.upper - 0.05)
        if not m.self_collision(q):
            way.append(q)
    seg = frames // (len(way) - 1) + 1
    s = 0.5 - 0.5 * np.cos(np.linspace(0, np.pi, seg))[:, None]
    path = np.vstack([a + s[:-1] * (b - a) for a, b in itertools.pairwise(way)] + [way[-1][None]])[:frames]
    step = np.abs(np.diff(path, axis=0)).max(axis=0)
    scale = min(1.0, float(np.min(0.5 * m.velocity_limit * dt / np.maximum(step, 1e-12))))
    return np.clip(home + scale * (path - home), m.lower, m.upper)


def grasp_from_poses(
    poses: np.ndarray, dt: float = 1 / 30, side: str = "right", valid: np.ndarray | None = None
) -> rwsdk.GraspAction:
    """GraspAction (canonical) with ``poses`` (T, 4, 4) and closure ramping 0 -> 1."""
    T = len(poses)
    return rwsdk.GraspAction(
        side=side, timestamps=np.arange(T) * dt, ee_poses=poses, closure=np.linspace(0.0, 1.0, T), valid=valid
    )
