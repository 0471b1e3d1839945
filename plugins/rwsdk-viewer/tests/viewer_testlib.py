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
