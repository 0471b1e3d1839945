"""Replay with rendered camera frames: the optional observations of an :class:`Episode`."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import ValidationError

CAMERAS = ("third_person", "wrist")


def replay_with_frames(
    simulator: Any,
    embodiment: Any,
    trajectory: Any,
    demo: Any,
    *,
    cameras: tuple[str, ...] = CAMERAS,
    width: int = 128,
    height: int = 96,
    mode: str = "auto",
) -> tuple[Any, dict[str, NDArray[np.uint8]]]:
    """Replay in the MuJoCo simulator plugin and grab each camera on every frame.

    Returns:
        (replay report, camera -> (T, height, width, 3) uint8). Set ``MUJOCO_GL`` (egl / osmesa) before
        mujoco is first imported on a machine without a display.
    """
    import mujoco

    if width <= 0 or height <= 0 or width % 2 or height % 2:
        raise ValidationError("replay_with_frames size", "positive even width and height [px]", f"{width} x {height}")
    grabbed: dict[str, list[NDArray[np.uint8]]] = {c: [] for c in cameras}
    state: dict[str, Any] = {}
    opt = mujoco.MjvOption()
    opt.sitegroup[:] = 0

    def on_frame(k: int) -> None:
        sc = simulator.last_scene
        if "r" not in state:
            state["r"] = mujoco.Renderer(sc.model, height, width)
        for cam in cameras:
            state["r"].update_scene(sc.data, camera=cam, scene_option=opt)
            grabbed[cam].append(state["r"].render().copy())

    try:
        report = simulator.replay(embodiment, trajectory, demo, mode=mode, on_frame=on_frame)
    finally:
        if "r" in state:
            state["r"].close()
    return report, {c: np.stack(v) for c, v in grabbed.items()}
