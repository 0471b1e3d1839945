"""Shared helpers of the rwsdk-viewer tests: a generated demo, its retargeted trajectories, free ports."""

from __future__ import annotations

import functools
import socket
from pathlib import Path
from typing import Any

import rwsdk


@functools.cache
def demo(seed: int = 0) -> Any:
    """Generated pick-and-place demo ``seed`` (world frame, as a user's file would be)."""
    return rwsdk.generate_pick_and_place(seed=seed)


@functools.cache
def trajectory(arm: str, seed: int = 0) -> Any:
    """``demo(seed)`` canonicalized and retargeted to ``arm``."""
    return rwsdk.retarget(rwsdk.canonicalize(demo(seed))[0], arm)


def write_files(folder: Path, arms: tuple[str, ...], seed: int = 0) -> tuple[Path, list[Path]]:
    """The demo and one trajectory per arm saved as native files under ``folder``."""
    demo_path = rwsdk.save(demo(seed), folder / "demo.npz")
    return Path(demo_path), [Path(rwsdk.save(trajectory(a, seed), folder / f"{a}.npz")) for a in arms]


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


REPO = Path(__file__).resolve().parents[3]
KIND_DEMOS = {  # a real recording per kind, cut to a few frames so every test stays fast
    "hand": REPO / "rwsdk" / "samples" / "mediapipe_right_hand" / "right_hand_keypoints.npy",  # MediaPipe, right hand
    "body": REPO / "tests" / "data" / "bvh_cmu" / "131_01.bvh",  # CMU mocap, BVH body
}
BODY_EMBODIMENTS = ("g1",)


@functools.cache
def kind_demo(source: str, frames: int = 24, step: int = 4) -> Any:
    """The ``source`` recording (``"hand"`` / ``"body"``, world frame) cut to ``frames`` samples, one every ``step``."""
    from rwsdk.core.resample import resample_demo

    full = rwsdk.load_demo(KIND_DEMOS[source])
    t = full.timestamps[: frames * step : step]
    return resample_demo(full, t, t)


@functools.cache
def kind_trajectory(embodiment: str) -> Any:
    """A trajectory of any kind: arms from the generated pick-and-place demo, humanoids from the BVH body, hands
    and arm + hand composites from the MediaPipe hand (each canonicalized first)."""
    info = rwsdk.get_embodiment(embodiment).info()
    if info["kind"] == "arm":
        return trajectory(embodiment)
    source = "body" if embodiment in BODY_EMBODIMENTS else "hand"
    return rwsdk.retarget(rwsdk.canonicalize(kind_demo(source))[0], embodiment)


def write_kind_files(folder: Path, source: str, embodiment: str) -> tuple[Path, Path]:
    """The cut ``source`` recording (native file) and its trajectory on ``embodiment`` under ``folder``."""
    demo_path = rwsdk.save(kind_demo(source), folder / f"{source}.npz")
    return Path(demo_path), Path(rwsdk.save(kind_trajectory(embodiment), folder / f"{embodiment}.npz"))


HOT3D = REPO / "tests" / "data" / "hot3d" / "P0003_c701bd11"  # a real Aria capture: both hands, six objects


@functools.cache
def hot3d_trajectory(arm: str) -> Any:
    """The bundled HOT3D capture canonicalized and retargeted to ``arm`` (its right hand, as ``rwsdk retarget``)."""
    return rwsdk.retarget(rwsdk.canonicalize(rwsdk.load_demo(HOT3D))[0], arm)


def write_hot3d_files(folder: Path, arms: tuple[str, ...]) -> tuple[Path, list[Path]]:
    """The HOT3D capture folder (read in place) and one trajectory file per arm under ``folder``."""
    return HOT3D, [Path(rwsdk.save(hot3d_trajectory(a), folder / f"{a}.npz")) for a in arms]
