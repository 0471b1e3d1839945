"""The simulator's compiled-scene cache is keyed by the object's geometry, not by the identity of its mesh."""

from __future__ import annotations

import dataclasses

import numpy as np
import trimesh
from mujoco_testlib import demo, embodiment, simulator


def _with_box(d, size: float):
    obj = d.objects[0]
    box = dataclasses.replace(obj, mesh=trimesh.creation.box((size, size, 0.08)))
    return dataclasses.replace(d, objects=(box,))


def _object_half_width(sc) -> float:
    import mujoco

    body = mujoco.mj_name2id(sc.model, mujoco.mjtObj.mjOBJ_BODY, f"obj_{demo().objects[0].name}")
    geoms = np.flatnonzero(sc.model.geom_bodyid == body)
    return float(max(sc.model.geom_rbound[g] for g in geoms))


def test_a_different_mesh_gets_its_own_scene_and_the_same_mesh_reuses_it() -> None:
    sim, emb = simulator(), embodiment("panda")
    names = emb.joint_names
    small = sim.scene(emb, names, _with_box(demo(), 0.04)).model
    large = sim.scene(emb, names, _with_box(demo(), 0.06)).model
    assert small is not large
    assert _object_half_width(sim.scene(emb, names, _with_box(demo(), 0.06))) > _object_half_width(
        sim.scene(emb, names, _with_box(demo(), 0.04))
    )
    # the same geometry content in a new mesh object: the compiled scene is reused
    assert sim.scene(emb, names, _with_box(demo(), 0.04)).model is small
