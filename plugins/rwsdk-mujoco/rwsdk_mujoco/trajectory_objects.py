"""Which objects a kinematic replay shows, and on which clock: the trajectory's own when it carries them.

A :class:`rwsdk.RobotTrajectory` may carry ``objects`` (ObjectTracks on its own frames, where the robot handles
them: a humanoid's box moves with its hands). A kinematic replay then shows those, posed at trajectory frame k;
without them it shows the demo's objects at the demo frame each trajectory frame plays
(:func:`rwsdk_mujoco.clock.source_frames`), as before. A trajectory object without a mesh takes the mesh of the
demo's object of the same name.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from rwsdk_mujoco.clock import source_frames


@dataclasses.dataclass(frozen=True)
class ShownObjects:
    """The objects a posed scene shows, looked up by name as a demo's (``objects``, ``object(name)``)."""

    objects: tuple[Any, ...]

    def object(self, name: str) -> Any:
        return next(o for o in self.objects if o.name == name)


def _meshed(trajectory: Any, demo: Any) -> tuple[Any, ...]:
    """The trajectory's objects, each with a mesh where it or the demo's same-name object has one."""
    demo_meshes = {o.name: o for o in getattr(demo, "objects", ()) or ()}
    out = []
    for o in trajectory.objects:
        if o.mesh is None and o.name in demo_meshes and demo_meshes[o.name].mesh is not None:
            src = demo_meshes[o.name]
            o = dataclasses.replace(o, mesh=src.mesh, scale=src.scale)
        out.append(o)
    return tuple(out)


def shown_objects(trajectory: Any, demo: Any) -> tuple[Any, np.ndarray | None, str]:
    """(holder, played, source): ``holder.objects`` are the objects to show (a :class:`ShownObjects` of the
    trajectory's, or the demo itself), ``played`` (T,) the frame of ``holder`` shown at trajectory frame k, and
    ``source`` ``"trajectory"``, ``"demo"`` or ``"none"``. Only objects with a mesh and a valid frame count.
    """
    objects = getattr(trajectory, "objects", ()) or ()
    if objects:
        tracks = tuple(o for o in _meshed(trajectory, demo) if o.mesh is not None and np.asarray(o.valid, bool).any())
        if tracks:
            return ShownObjects(tracks), np.arange(trajectory.num_frames), "trajectory"
    if demo is None or not any(o.mesh is not None and np.asarray(o.valid, bool).any() for o in demo.objects):
        return None, None, "none"
    return demo, source_frames(trajectory, demo), "demo"


def posing_shown(scene: Any, tracks: tuple[Any, ...], on_frame: Callable[[int], None] | None) -> Callable[[int], None] | None:
    """A per-frame hook that poses the scene's shown objects (:attr:`rwsdk_mujoco.scene.Scene.shown`) at trajectory
    frame k (an invalid frame keeps the last valid pose), updates the kinematics, then runs ``on_frame(k)``;
    ``on_frame`` itself when nothing is shown."""
    if not tracks:
        return on_frame
    import mujoco

    from rwsdk.conventions import matrix_to_quat_wxyz

    def hook(k: int) -> None:
        for o in tracks:
            if o.valid[k]:
                mid = scene.shown[o.name]
                scene.data.mocap_pos[mid] = o.poses[k, :3, 3]
                scene.data.mocap_quat[mid] = matrix_to_quat_wxyz(o.poses[k, :3, :3])
        mujoco.mj_kinematics(scene.model, scene.data)
        if on_frame is not None:
            on_frame(k)

    return hook
