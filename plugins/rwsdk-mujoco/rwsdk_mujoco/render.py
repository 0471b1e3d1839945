"""Offscreen rendering of a replay to MP4: human demo | third-person view | wrist view, side by side.

MuJoCo picks its OpenGL backend from ``MUJOCO_GL`` when it is first imported (``rwsdk render --gl`` sets it
before that import). The human demo panel is a second small MuJoCo scene seen from the same third-person
camera: the table, the demo's object at its recorded pose and the 21 hand keypoints as spheres. Frames are written with imageio's
FFMPEG writer (``imageio-ffmpeg`` ships the ffmpeg binary), H.264 in an MP4 container.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from rwsdk.errors import MissingDependencyError, ValidationError
from rwsdk_mujoco.clock import source_frames

SHADOW_MAX = 4096
"""MuJoCo's default shadow map edge [texels] (``visual/quality/shadowsize``), kept for images of 1024 px and up."""


def shadow_size(width: int, height: int) -> int:
    """The shadow map edge [texels] for a ``width`` x ``height`` image: 4 texels per pixel of its longer side, a power
    of two in [256, :data:`SHADOW_MAX`].

    The default 4096 x 4096 map is drawn for every frame whatever the image size; with software OpenGL (EGL/OSMesa
    on a CPU) it was 90 % of the time of a 64 x 48 frame of the TACO panda scene (20.9 ms, 2.0 ms at 256; no
    shadows 0.7 ms). At 4 texels per pixel a shadow edge stays sharper than one pixel.
    """
    n = 4 * max(int(width), int(height), 1)
    return int(min(SHADOW_MAX, max(256, 1 << (n - 1).bit_length())))


def offscreen_renderer(model: Any, height: int, width: int) -> Any:
    """A ``mujoco.Renderer`` of ``model`` whose shadow map is sized for its images (:func:`shadow_size`); the
    model's ``vis.quality.shadowsize`` is set before the GL context is made (MuJoCo reads it there)."""
    import mujoco

    model.vis.quality.shadowsize = shadow_size(width, height)
    return mujoco.Renderer(model, height, width)


def _demo_scene(demo: Any, sim_scene: Any) -> tuple[Any, Any]:
    """MjModel / MjData: table (a floor for a posed scene) + mocap objects (the demo's poses; a grey sphere for an
    object without a mesh) + 21 mocap keypoint spheres per hand + a sphere per body joint, and the camera."""
    import mujoco

    from rwsdk_mujoco.objects import object_geometry

    m = sim_scene.model
    spec = mujoco.MjSpec()
    cam = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, "third_person")
    spec.worldbody.add_camera(name="third_person", pos=m.cam_pos[cam], quat=m.cam_quat[cam], fovy=float(m.cam_fovy[cam]))
    spec.worldbody.add_light(pos=[0.0, 0.0, 2.0], dir=[0.0, 0.0, -1.0], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    z = sim_scene.table_z
    if sim_scene.posed is None:
        spec.worldbody.add_geom(
            type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.7, 0.7, 0.02], pos=[0.0, -0.2, z - 0.02], rgba=[0.6, 0.5, 0.4, 1]
        )
    else:  # a humanoid walks off any table; the human's floor is under its own lowest joint
        if demo.body is not None and np.isfinite(demo.body.positions[..., 2]).any():
            z = min(z, float(np.nanmin(demo.body.positions[..., 2])))
        floor = mujoco.mjtGeom.mjGEOM_PLANE
        spec.worldbody.add_geom(type=floor, size=[0.0, 0.0, 0.05], pos=[0.0, 0.0, z], rgba=[0.6, 0.5, 0.4, 1])
    if demo.body is not None:
        for j in range(len(demo.body.joint_names)):
            b = spec.worldbody.add_body(name=f"body_kp{j}", mocap=True)
            b.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.03, 0, 0], rgba=[0.1, 0.3, 1.0, 1], contype=0, conaffinity=0)
    for obj in demo.objects:
        body = spec.worldbody.add_body(name=f"obj_{obj.name}", mocap=True)
        if obj.mesh is None:  # tracked without geometry: a marker at its origin (the robot panels leave it out)
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.02, 0, 0], rgba=[0.5, 0.5, 0.5, 1], contype=0, conaffinity=0)
            continue
        for i, verts in enumerate(object_geometry(obj).pieces):
            spec.add_mesh(name=f"{obj.name}_{i}", uservert=verts.ravel().tolist())
            body.add_geom(
                type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"{obj.name}_{i}", rgba=[0.85, 0.35, 0.2, 1], contype=0, conaffinity=0
            )
    for hand in demo.hands:
        for j in range(21):
            b = spec.worldbody.add_body(name=f"{hand.side}_kp{j}", mocap=True)
            b.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.012, 0, 0], rgba=[0.1, 0.3, 1.0, 1], contype=0, conaffinity=0)
    dm = spec.compile()
    return dm, mujoco.MjData(dm)


def _pose_demo(dm: Any, dd: Any, demo: Any, k: int) -> None:
    import mujoco

    from rwsdk.conventions import matrix_to_quat_wxyz

    for obj in demo.objects:
        mid = dm.body_mocapid[mujoco.mj_name2id(dm, mujoco.mjtObj.mjOBJ_BODY, f"obj_{obj.name}")]
        if obj.valid[k]:
            dd.mocap_pos[mid], dd.mocap_quat[mid] = obj.poses[k][:3, 3], matrix_to_quat_wxyz(obj.poses[k][:3, :3])
    for hand in demo.hands:
        for j in range(21):
            mid = dm.body_mocapid[mujoco.mj_name2id(dm, mujoco.mjtObj.mjOBJ_BODY, f"{hand.side}_kp{j}")]
            valid = hand.valid[k] and np.isfinite(hand.keypoints[k, j]).all()
            dd.mocap_pos[mid] = hand.keypoints[k, j] if valid else [0.0, 0.0, -10.0]  # invalid: out of view, never invented
    body = demo.body
    if body is not None:
        ok = True if body.valid is None else bool(body.valid[k])
        for j in range(len(body.joint_names)):
            mid = dm.body_mocapid[mujoco.mj_name2id(dm, mujoco.mjtObj.mjOBJ_BODY, f"body_kp{j}")]
            p = body.positions[k, j]
            dd.mocap_pos[mid] = p if ok and np.isfinite(p).all() else [0.0, 0.0, -10.0]
    mujoco.mj_forward(dm, dd)


def render_replay(
    simulator: Any, embodiment: Any, trajectory: Any, demo: Any, out: str | Path, *,
    width: int = 320, height: int = 240, mode: str = "auto", progress: bool = True, randomize: Any = None,
) -> tuple[Path, Any]:  # fmt: skip
    """Replay and write ``out`` (.mp4): [demo |] the scene's camera panels (arms: third-person | wrist; posed
    humanoids: third-person | side), ``width`` x ``height`` [px] each.

    Returns the output path and the replay report. ``randomize`` (a seed, a dict of options or a
    :class:`rwsdk_mujoco.randomize.VisualRandomization`) renders the robot panels from a randomized visual copy
    of the scene (:mod:`rwsdk_mujoco.randomize`); the physics is the same.

    Raises:
        MissingDependencyError: imageio / imageio-ffmpeg are not installed (extra ``render``).
        ValidationError: the panel size is not a positive multiple of 16 px.
    """
    import mujoco

    try:
        import imageio.v2 as imageio
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        raise MissingDependencyError("imageio-ffmpeg", "render", "rwsdk-mujoco") from None
    from tqdm import tqdm

    if width <= 0 or height <= 0 or width % 16 or height % 16:
        raise ValidationError("render size", "positive multiples of 16 px", f"{width} x {height}")
    if randomize is not None:
        from rwsdk_mujoco.randomize import RandomizedView, VisualRandomization

        randomize = VisualRandomization.of(randomize)
    played = None
    if demo is not None:  # a retimed trajectory plays each demo frame over several of its own
        played = source_frames(trajectory, demo)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fps = 1.0 / float(np.median(np.diff(trajectory.timestamps)))
    writer = imageio.get_writer(str(out), fps=fps, codec="libx264", quality=7, macro_block_size=16, ffmpeg_log_level="error")
    state: dict[str, Any] = {}
    bar = tqdm(total=trajectory.num_frames, desc=f"render {embodiment.name}", unit="frame", disable=not progress)

    hide_sites = mujoco.MjvOption()
    hide_sites.sitegroup[:] = 0  # the TCP site and robosuite's 10 m grip_site_cylinder helpers stay out of view

    def on_frame(k: int) -> None:
        sc = simulator.last_scene
        if "renderer" not in state:
            state["view"] = None if randomize is None else RandomizedView(sc, randomize, trajectory, demo)
            state["renderer"] = offscreen_renderer(sc.model if state["view"] is None else state["view"].model, height, width)
            if demo is not None and (sc.posed is None or demo.hands or demo.objects or demo.body is not None):
                dm, dd = _demo_scene(demo, sc)
                state["demo"] = (dm, dd, offscreen_renderer(dm, height, width))
        r = state["renderer"]
        panels = []
        if "demo" in state:
            dm, dd, dr = state["demo"]
            if sc.posed is not None:  # the posed scene's camera follows the robot: the demo panel's follows it too
                cam = mujoco.mj_name2id(sc.model, mujoco.mjtObj.mjOBJ_CAMERA, "third_person")
                dm.cam_pos[0] = sc.data.cam_xpos[cam]
                mujoco.mju_mat2Quat(dm.cam_quat[0], sc.data.cam_xmat[cam])
            _pose_demo(dm, dd, demo, int(played[k]))  # type: ignore[index]
            dr.update_scene(dd, camera="third_person")
            panels.append(dr.render())
        if state["view"] is not None:
            state["view"].sync(sc.data)
        for cam in sc.cameras:
            r.update_scene(sc.data if state["view"] is None else state["view"].data, camera=cam, scene_option=hide_sites)
            panels.append(r.render())
        writer.append_data(np.concatenate(panels, axis=1))
        bar.update(1)

    try:
        report = simulator.replay(embodiment, trajectory, demo, mode=mode, on_frame=on_frame)
    finally:
        writer.close()
        bar.close()
        for item in (state.get("renderer"), state.get("demo", (None, None, None))[2]):
            if item is not None:
                item.close()
    return out, report
