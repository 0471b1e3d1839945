"""Kinematic replay of an embodiment that is not a fixed-base arm (a floating-base humanoid, a free-floating hand).

The embodiment gives a :class:`rwsdk.kinematics.posed.PosedModel`: its model file, the root body's pose and the
joint values per frame, and the world positions of a few links by its own kinematics. The scene is that model
file (loaded like an arm's, :func:`rwsdk_mujoco.robot_mjcf.load_robot_spec`) with a free joint on its root body,
a floor (visual only) under the lowest listed link, a light and two cameras that follow the robot's centre of
mass (moved each frame): ``third_person`` (front-right, above) and ``side``, at a distance set by the robot's
size. Each frame sets ``qpos`` and runs MuJoCo's kinematics; the report's ``ee_error`` is the largest distance
between MuJoCo's and the embodiment's positions of those links. A posed model's ``attached`` ones (an arm + hand
composite: the hand on the arm's flange) are attached to the scene the same way, each with its own free root joint
and its names prefixed ``attached<i>_``.
"""

from __future__ import annotations

from collections.abc import Callable
from types import SimpleNamespace
from typing import Any

import numpy as np

from rwsdk.conventions import matrix_to_quat_wxyz
from rwsdk.errors import ValidationError
from rwsdk_mujoco.scene import Scene, _look_at

CAMERAS = (("third_person", (2.2, 1.6, 0.6)), ("side", (0.0, -2.8, 0.2)))  # name, direction from the robot


def build_posed_scene(pm: Any, demo: Any = None) -> Scene:
    """Compile the scene of ``pm``'s model file (a PosedModel) with ``demo``'s objects that have a mesh (mocap
    bodies, visual only). Nothing in it depends on a trajectory: :func:`run_posed` puts the floor and the
    cameras where the replayed one starts.

    Raises:
        ValidationError: the model has not exactly one top-level body, or names a joint or link MuJoCo lacks.
        FileFormatError: MuJoCo cannot load the model file.
    """
    import mujoco

    from rwsdk_mujoco.objects import object_geometry

    parts = pm.parts
    spec = _part_spec(pm)
    for i, part in enumerate(parts[1:], 1):
        spec.attach(_part_spec(part), prefix=_prefix(i), frame=spec.worldbody.add_frame())
    for geom in spec.geoms:  # kinematic replay: nothing collides
        geom.contype, geom.conaffinity = 0, 0
    shown = []
    for obj in () if demo is None else demo.objects:
        if obj.mesh is None or not np.asarray(obj.valid, bool).any():
            continue
        body = spec.worldbody.add_body(name=f"obj_{obj.name}", mocap=True)
        for i, verts in enumerate(object_geometry(obj).pieces):  # massless: the cameras follow the robot's centre of mass
            spec.add_mesh(name=f"obj_{obj.name}_piece{i}", uservert=verts.ravel().tolist())
            body.add_geom(
                type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"obj_{obj.name}_piece{i}", rgba=[0.85, 0.35, 0.2, 1.0],
                contype=0, conaffinity=0, mass=0.0,
            )  # fmt: skip
        shown.append(obj.name)
    spec.worldbody.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 0.05], rgba=[0.55, 0.5, 0.45, 1.0],
        contype=0, conaffinity=0,
    )  # fmt: skip
    spec.worldbody.add_light(name="sun", pos=[0.0, 0.0, 4.0], dir=[0.0, 0.0, -1.0], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    for name, _ in CAMERAS:  # fixed cameras that run_posed moves with the centre of mass each frame
        spec.worldbody.add_camera(name=name, fovy=50.0)
    try:
        m = spec.compile()
    except ValueError as exc:
        raise ValidationError(
            f"mujoco posed scene({pm.name})", "a scene MuJoCo can compile", str(exc).replace("\n", " ")
        ) from None
    d = mujoco.MjData(m)
    layout = []  # per posed part: (free joint qpos address, joint -> qpos address, link -> body id)
    for i, part in enumerate(parts):
        pre = _prefix(i)
        free = int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{pre}{ROOT_FREE}")])
        columns = {}
        for name in part.joints:
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, pre + name)
            if jid < 0:
                raise ValidationError(f"mujoco posed scene({part.name}).joints", f"joints of {part.source_path.name}", repr(name))
            columns[name] = int(m.jnt_qposadr[jid])
        bodies = {}
        for name in part.links:
            bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, pre + name)
            if bid < 0:
                raise ValidationError(f"mujoco posed scene({part.name}).links", f"bodies of {part.source_path.name}", repr(name))
            bodies[name] = bid
        layout.append((free, columns, bodies))
    mocap = {n: int(m.body_mocapid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"obj_{n}")]) for n in shown}
    posed = (tuple(layout), mocap)
    cameras = tuple(name for name, _ in CAMERAS)
    return Scene(m, d, {}, {}, -1, 1, {}, frozenset(range(1, m.nbody)), 0.0, cameras=cameras, posed=posed)


ROOT_FREE = "root_free"  # the free joint every posed part's top body gets (an unnamed one of the file is named so)


def _prefix(i: int) -> str:
    """Name prefix of posed part ``i`` in the scene (none for the main model)."""
    return "" if i == 0 else f"attached{i}_"


def _part_spec(part: Any) -> Any:
    """The MjSpec of one posed part's model file, its one top-level body on a free joint named :data:`ROOT_FREE`."""
    import mujoco

    from rwsdk_mujoco.robot_mjcf import load_robot_spec

    source = SimpleNamespace(
        name=part.name, source_path=part.source_path, source_format=part.source_format, package_dirs=part.package_dirs,
        base_pose=np.eye(4),
    )  # fmt: skip
    spec = load_robot_spec(source)
    tops = list(spec.worldbody.bodies)
    if len(tops) != 1:
        raise ValidationError(f"mujoco posed scene({part.name})", "a model with one top-level body", f"{len(tops)} bodies")
    free = [j for j in tops[0].joints if j.type == mujoco.mjtJoint.mjJNT_FREE]
    if free:
        free[0].name = ROOT_FREE
    else:
        tops[0].add_freejoint(name=ROOT_FREE)
    return spec


def _links(pm: Any) -> list[np.ndarray]:
    """(T, 3) [m] positions of every listed link of every posed part."""
    return [v for part in pm.parts for v in part.links.values()]


def _place(scene: Scene, pm: Any, demo: Any) -> dict[int, np.ndarray]:
    """Floor under the lowest listed link (and the shown objects at their first frame), cameras at 3.5 x the
    robot's size (root to its farthest listed link at frame 0: ~2.7 m for a humanoid, ~0.6 m for a hand) from
    the root; camera id -> its offset from the centre of mass, which it keeps."""
    import mujoco

    from rwsdk_mujoco.objects import object_geometry

    m, d = scene.model, scene.data
    layout, mocap = scene.posed
    start = np.asarray(pm.root_poses[0], float)
    centre = start[:3, 3]
    floor = min((float(v[:, 2].min()) for v in _links(pm)), default=float(centre[2]))
    for name in mocap:
        obj = demo.object(name)
        pose = obj.poses[int(np.flatnonzero(obj.valid)[0])]
        for verts in object_geometry(obj).pieces:
            floor = min(floor, float((verts @ pose[:3, :3].T + pose[:3, 3])[:, 2].min()))
    m.geom_pos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")] = [centre[0], centre[1], floor]
    scene.table_z = floor
    _set_frame(d, pm, 0, layout)
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    com = d.subtree_com[0].copy()
    size = max((float(np.linalg.norm(v[0] - centre)) for v in _links(pm)), default=0.5)
    distance = 3.5 * max(size, 0.15)
    offsets = {}
    for name, direction in CAMERAS:
        eye = centre + distance * np.asarray(direction) / np.linalg.norm(direction)
        x, y = np.reshape(_look_at(eye, centre), (2, 3))
        cam = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, name)
        m.cam_quat[cam] = matrix_to_quat_wxyz(np.column_stack([x, y, np.cross(x, y)]))
        offsets[cam] = eye - com
    return offsets


def _set_frame(d: Any, pm: Any, k: int, layout: tuple) -> None:
    for part, (free, columns, _) in zip(pm.parts, layout, strict=True):
        root = part.root_poses[k]
        d.qpos[free : free + 3] = root[:3, 3]
        d.qpos[free + 3 : free + 7] = matrix_to_quat_wxyz(root[:3, :3])
        for name, adr in columns.items():
            d.qpos[adr] = part.joints[name][k]


def run_posed(
    scene: Scene, pm: Any, on_frame: Callable[[int], None] | None = None, demo: Any = None, played: Any = None
) -> np.ndarray:
    """Pose ``scene`` frame by frame from ``pm`` (and the shown objects from ``demo`` frame ``played[k]``); (T,)
    largest link position error [m] per frame."""
    import mujoco

    m, d = scene.model, scene.data
    layout, mocap = scene.posed
    offsets = _place(scene, pm, demo)
    tracked = [(part.links[n], b) for part, (_, _, bodies) in zip(pm.parts, layout, strict=True) for n, b in bodies.items()]
    shown = [(mid, demo.object(name)) for name, mid in mocap.items()]
    err = np.zeros(pm.num_frames)
    for k in range(pm.num_frames):
        _set_frame(d, pm, k, layout)
        for mid, obj in shown:
            f = int(played[k])
            if obj.valid[f]:  # an invalid frame keeps the last valid pose
                d.mocap_pos[mid], d.mocap_quat[mid] = obj.poses[f][:3, 3], matrix_to_quat_wxyz(obj.poses[f][:3, :3])
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)  # the cameras follow the centre of mass
        for cam, offset in offsets.items():
            m.cam_pos[cam] = d.subtree_com[0] + offset
        mujoco.mj_camlight(m, d)
        if tracked:
            err[k] = max(float(np.linalg.norm(d.xpos[b] - pos[k])) for pos, b in tracked)
        if on_frame is not None:
            on_frame(k)
    return err
