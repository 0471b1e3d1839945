"""A render-only ``mujoco.MjSpec`` copy of a compiled scene: what the cameras see, with no physics.

The copy has one mocap body per scene body that carries a visible geom (groups 0-2, the ones MuJoCo's
default :class:`mujoco.MjvOption` draws) or a camera; geoms keep their compiled local pose, size, colour,
material and mesh (vertices, faces and normals as compiled), cameras their local pose and field of view.
:meth:`VisualCopy.sync` puts every mocap body at its scene body's pose, so the copy renders the scene's
current state. The scene's own model and data are never changed: edits of the copy are visual only.
Textures, lights, sites, tendons and flexes of the scene are not copied (the scenes rwsdk builds have no
textures; lights are set by :mod:`rwsdk_mujoco.randomize`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

VISIBLE_GROUPS = 3  # geom groups 0, 1, 2 are drawn by default


def _name(m: Any, obj: Any, i: int, prefix: str) -> str:
    import mujoco

    return mujoco.mj_id2name(m, obj, i) or f"{prefix}{i}"


def _add_meshes(spec: Any, m: Any, used: set[int]) -> None:
    import mujoco

    for i in sorted(used):
        va, vn = int(m.mesh_vertadr[i]), int(m.mesh_vertnum[i])
        fa, fn = int(m.mesh_faceadr[i]), int(m.mesh_facenum[i])
        na, nn = int(m.mesh_normaladr[i]), int(m.mesh_normalnum[i])
        spec.add_mesh(
            name=f"vc_mesh{i}",
            uservert=m.mesh_vert[va : va + vn].ravel().tolist(),
            userface=m.mesh_face[fa : fa + fn].ravel().tolist(),
            usernormal=m.mesh_normal[na : na + nn].ravel().tolist(),
            userfacenormal=m.mesh_facenormal[fa : fa + fn].ravel().tolist(),
            inertia=mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL,  # flat visual meshes have no volume; mocap bodies need no mass
        )


def _add_materials(spec: Any, m: Any) -> None:
    for i in range(m.nmat):
        spec.add_material(
            name=f"vc_mat{i}", rgba=m.mat_rgba[i].tolist(), specular=float(m.mat_specular[i]),
            shininess=float(m.mat_shininess[i]), reflectance=float(m.mat_reflectance[i]), emission=float(m.mat_emission[i]),
        )  # fmt: skip


@dataclass
class VisualCopy:
    """The copy and its bookkeeping.

    Attributes:
        spec: the ``mujoco.MjSpec`` (edit it, then :meth:`compile`).
        bodies: scene body id -> name of its mocap body in the copy (world geoms sit on the copy's world).
        geom_names: scene geom id -> name of its geom in the copy.
        model, data: the compiled copy (None until :meth:`compile`).
    """

    spec: Any
    bodies: dict[int, str]
    geom_names: dict[int, str]
    model: Any = None
    data: Any = None
    _mocap: np.ndarray | None = None
    _src: np.ndarray | None = None

    def compile(self) -> None:
        """Compile :attr:`spec` into :attr:`model` / :attr:`data`."""
        import mujoco

        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        ids = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, n) for n in self.bodies.values()]
        self._mocap = np.array([self.model.body_mocapid[i] for i in ids], int)
        self._src = np.array(list(self.bodies), int)

    def sync(self, scene_data: Any) -> None:
        """Pose every mocap body like its scene body in ``scene_data`` (the scene's MjData) and update kinematics."""
        import mujoco

        self.data.mocap_pos[self._mocap] = scene_data.xpos[self._src]
        self.data.mocap_quat[self._mocap] = scene_data.xquat[self._src]
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)


def visual_copy(m: Any) -> VisualCopy:
    """The render-only :class:`VisualCopy` of compiled model ``m`` (an ``mujoco.MjModel``), not yet compiled."""
    import mujoco

    spec = mujoco.MjSpec()
    spec.modelname = "visual_copy"
    spec.stat.extent, spec.stat.center = float(m.stat.extent), m.stat.center.tolist()  # near / far clipping planes
    spec.visual.global_.offwidth, spec.visual.global_.offheight = int(m.vis.global_.offwidth), int(m.vis.global_.offheight)
    hl = m.vis.headlight
    spec.visual.headlight.ambient, spec.visual.headlight.diffuse = hl.ambient.tolist(), hl.diffuse.tolist()
    spec.visual.headlight.specular, spec.visual.headlight.active = hl.specular.tolist(), int(hl.active)
    visible = [g for g in range(m.ngeom) if m.geom_group[g] < VISIBLE_GROUPS]
    _add_meshes(spec, m, {int(m.geom_dataid[g]) for g in visible if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH})
    _add_materials(spec, m)
    carriers = sorted({int(m.geom_bodyid[g]) for g in visible} | {int(b) for b in m.cam_bodyid} - {0})
    bodies, parents = {}, {0: spec.worldbody}
    for b in carriers:
        name = f"vc_{_name(m, mujoco.mjtObj.mjOBJ_BODY, b, 'body')}"
        parents[b] = spec.worldbody.add_body(name=name, mocap=True)
        bodies[b] = name
    geom_names = {}
    for g in visible:
        name = f"vc_{_name(m, mujoco.mjtObj.mjOBJ_GEOM, g, 'geom')}"
        geom = parents[int(m.geom_bodyid[g])].add_geom(
            name=name, type=mujoco.mjtGeom(int(m.geom_type[g])), size=m.geom_size[g].tolist(), pos=m.geom_pos[g].tolist(),
            quat=m.geom_quat[g].tolist(), rgba=m.geom_rgba[g].tolist(), group=int(m.geom_group[g]), contype=0, conaffinity=0,
        )  # fmt: skip
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            geom.meshname = f"vc_mesh{int(m.geom_dataid[g])}"
        if m.geom_matid[g] >= 0:
            geom.material = f"vc_mat{int(m.geom_matid[g])}"
        geom_names[g] = name
    for c in range(m.ncam):
        parents[int(m.cam_bodyid[c])].add_camera(
            name=_name(m, mujoco.mjtObj.mjOBJ_CAMERA, c, "camera"), pos=m.cam_pos[c].tolist(), quat=m.cam_quat[c].tolist(),
            fovy=float(m.cam_fovy[c]),
        )  # fmt: skip
    return VisualCopy(spec, bodies, geom_names)
