"""Replay with rendered camera frames: the optional observations of an :class:`Episode`."""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import ValidationError

CAMERAS = ("third_person", "wrist")
MAX_MESH_CELL = 0.05
"""[m] the coarsest ``mesh_cell`` :func:`replay_with_frames` takes."""


@functools.lru_cache(maxsize=256)
def _clustered(vertices: bytes, faces: bytes, cell: float) -> tuple[np.ndarray, np.ndarray] | None:
    """(vertices (V', 3), faces (F', 3)) of a mesh given as float64 / int32 bytes with its vertices snapped to a grid
    of ``cell`` [m] and merged (trimesh: ``merge_vertices``, degenerate and duplicate faces dropped); None when fewer
    than 4 faces would be left (the mesh is kept as it is)."""
    import trimesh

    v = np.frombuffer(vertices).reshape(-1, 3)
    f = np.frombuffer(faces, np.int32).reshape(-1, 3)
    tm = trimesh.Trimesh(np.round(v / cell) * cell, f, process=False)
    tm.merge_vertices()
    tm.update_faces(tm.nondegenerate_faces())
    tm.update_faces(tm.unique_faces())
    tm.remove_unreferenced_vertices()
    return None if len(tm.faces) < 4 else (np.array(tm.vertices), np.array(tm.faces))


class CoarseView:
    """A render-only copy of a scene (:func:`rwsdk_mujoco.visual_copy`, with the scene's lights) whose visual meshes
    are vertex-clustered on a grid of ``cell`` [m]: software OpenGL draws every triangle whatever the image size,
    and the arms' model files carry 100k-270k visual faces (iiwa7: 113 ms of CPU per 64 x 48 frame of the TACO
    take, 36 ms from this copy at 4 mm). :meth:`sync` poses it like the scene before each render. Attributes ``model``, ``data``,
    ``faces`` (before, after)."""

    def __init__(self, scene: Any, cell: float):
        import mujoco
        from rwsdk_mujoco import visual_copy

        m = scene.model
        self._copy = visual_copy(m)
        spec = self._copy.spec
        for i in range(m.nlight):
            spec.worldbody.add_light(
                pos=m.light_pos[i].tolist(), dir=m.light_dir[i].tolist(), type=mujoco.mjtLightType(int(m.light_type[i])),
                diffuse=m.light_diffuse[i].tolist(), ambient=m.light_ambient[i].tolist(),
                specular=m.light_specular[i].tolist(), castshadow=bool(m.light_castshadow[i]),
            )  # fmt: skip
        before = after = 0
        for mesh in spec.meshes:
            v = np.ascontiguousarray(np.asarray(mesh.uservert, float).reshape(-1, 3))
            f = np.ascontiguousarray(np.asarray(mesh.userface, np.int32).reshape(-1, 3))
            before += len(f)
            coarse = _clustered(v.tobytes(), f.tobytes(), float(cell))
            if coarse is not None:
                mesh.uservert, mesh.userface = coarse[0].ravel().tolist(), coarse[1].ravel().tolist()
                mesh.usernormal, mesh.userfacenormal = [], []  # MuJoCo computes them for the new faces
                f = coarse[1]
            after += len(f)
        self._copy.compile()
        self.model, self.data, self.faces = self._copy.model, self._copy.data, (before, after)

    def sync(self, scene_data: Any) -> None:
        self._copy.sync(scene_data)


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
    mesh_cell: float | None = None,
    quality: str = "full",
) -> tuple[Any, dict[str, NDArray[np.uint8]]]:
    """Replay in the MuJoCo simulator plugin and grab each camera on every frame.

    Returns:
        (replay report, camera -> (T, height, width, 3) uint8), T the trajectory's frames (a retimed trajectory
        has more than its demo; the simulator plays the demo through ``metadata["source_time"]``). Set
        ``MUJOCO_GL`` (egl / osmesa) before mujoco is first imported on a machine without a display. ``randomize``
        (a seed, a dict of options or a ``rwsdk_mujoco.randomize.VisualRandomization``) grabs the frames from a
        randomized visual copy of the scene. ``after_frame(k)``, if given, runs after each frame's images are grabbed
        (a :class:`rwsdk_export.replay_state.ReplayRecorder` records the simulated state and the camera poses).
        ``mesh_cell`` [m] (not with ``randomize``): grab the frames from a :class:`CoarseView` of the scene, its visual
        meshes clustered on that grid (iiwa7 at 4 mm: 262k -> 73k faces, 3.2x less CPU per 64 x 48 frame, mean
        pixel difference 1.0 / 255); None renders the scene's own meshes. ``quality``
        (:data:`rwsdk_mujoco.QUALITIES`): ``"full"`` (shadows, 4x multisampling), ``"fast"`` (no multisampling: mean
        pixel difference under 1 / 255, ~1.8x less CPU), ``"flat"`` (no shadows either: a visibly different picture,
        3-6x less CPU than full on the arms' meshes); measured in docs/data_engine.md, "Rendering at dataset scale".
    """
    import mujoco
    from rwsdk_mujoco import QUALITIES, make_renderer

    if quality not in QUALITIES:
        raise ValidationError("replay_with_frames quality", f"one of {list(QUALITIES)}", repr(quality))
    if width <= 0 or height <= 0 or width % 2 or height % 2:
        raise ValidationError("replay_with_frames size", "positive even width and height [px]", f"{width} x {height}")
    if mesh_cell is not None and not (isinstance(mesh_cell, (int, float)) and 0 < mesh_cell <= MAX_MESH_CELL):
        raise ValidationError("replay_with_frames mesh_cell", f"a cell in (0, {MAX_MESH_CELL}] m or None", repr(mesh_cell))
    if mesh_cell is not None and randomize is not None:
        raise ValidationError("replay_with_frames mesh_cell", "None with randomize (that view has its own copy)", repr(mesh_cell))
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
            if randomize is not None:
                state["view"] = RandomizedView(sc, randomize, trajectory, demo)
            else:
                state["view"] = None if mesh_cell is None else CoarseView(sc, mesh_cell)
            state["r"] = make_renderer(sc.model if state["view"] is None else state["view"].model, height, width, quality)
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
