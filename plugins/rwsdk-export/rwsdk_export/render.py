"""Replay with rendered camera frames: the optional observations of an :class:`Episode`."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import ValidationError

CAMERAS = ("third_person", "wrist")


def episode_randomization(base: int | dict[str, Any], episode_id: str) -> dict[str, Any]:
    """Visual randomization options of one episode: ``base`` (a seed or options with ``seed``), its seed mixed with
    ``episode_id`` (``np.random.SeedSequence([seed, crc32(episode_id)])``), so every episode gets its own draw."""
    import zlib

    opts = {"seed": base} if isinstance(base, int) else dict(base)
    mixed = np.random.SeedSequence([int(opts.get("seed", 0)), zlib.crc32(episode_id.encode())]).generate_state(1)[0]
    return {**opts, "seed": int(mixed) & 0x7FFFFFFF}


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
    randomize: Any = None,
    after_frame: Any = None,
) -> tuple[Any, dict[str, NDArray[np.uint8]]]:
    """Replay in the MuJoCo simulator plugin and grab each camera on every frame.

    Returns:
        (replay report, camera -> (T, height, width, 3) uint8), T the trajectory's frames (a retimed trajectory
        has more than its demo; the simulator plays the demo through ``metadata["source_time"]``). Set
        ``MUJOCO_GL`` (egl / osmesa) before mujoco is first imported on a machine without a display. ``randomize``
        (a seed, a dict of options or a ``rwsdk_mujoco.randomize.VisualRandomization``) grabs the frames from a
        randomized visual copy of the scene. ``after_frame(k)``, if given, runs after each frame's images are grabbed
        (a :class:`rwsdk_export.replay_state.ReplayRecorder` records the simulated state and the camera poses).
    """
    import mujoco
    from rwsdk_mujoco import offscreen_renderer

    if width <= 0 or height <= 0 or width % 2 or height % 2:
        raise ValidationError("replay_with_frames size", "positive even width and height [px]", f"{width} x {height}")
    if randomize is not None:
        from rwsdk_mujoco import RandomizedView, VisualRandomization

        randomize = VisualRandomization.of(randomize)
    grabbed: dict[str, list[NDArray[np.uint8]]] = {c: [] for c in cameras}
    state: dict[str, Any] = {}
    opt = mujoco.MjvOption()
    opt.sitegroup[:] = 0

    def on_frame(k: int) -> None:
        sc = simulator.last_scene
        if "r" not in state:
            state["view"] = None if randomize is None else RandomizedView(sc, randomize, trajectory, demo)
            state["r"] = offscreen_renderer(sc.model if state["view"] is None else state["view"].model, height, width)
        if state["view"] is not None:
            state["view"].sync(sc.data)
        for cam in cameras:
            state["r"].update_scene(sc.data if state["view"] is None else state["view"].data, camera=cam, scene_option=opt)
            grabbed[cam].append(state["r"].render().copy())
        if after_frame is not None:
            after_frame(k)

    try:
        report = simulator.replay(embodiment, trajectory, demo, mode=mode, on_frame=on_frame)
    finally:
        if "r" in state:
            state["r"].close()
    return report, {c: np.stack(v) for c, v in grabbed.items()}
