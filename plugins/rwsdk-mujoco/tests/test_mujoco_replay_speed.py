"""The replay's speed measures keep its results: one constraint solve per step (no islands), the vectorised
contact bookkeeping, and the cached object geometry."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
from mujoco_testlib import demo, embodiment, simulator, trajectory
from rwsdk_mujoco.episode import _contacts, _touch_masks
from rwsdk_mujoco.objects import object_geometry


def _contacts_by_loop(sc, obj_body: int) -> tuple[float, set[tuple[int, int]]]:
    """Reference: the deepest penetration and the object-robot geom pairs, one contact at a time."""
    m, d = sc.model, sc.data
    pen, pairs = 0.0, set()
    for i in range(d.ncon):
        c = d.contact[i]
        pen = max(pen, -float(c.dist))
        b1, b2 = int(m.geom_bodyid[c.geom1]), int(m.geom_bodyid[c.geom2])
        if obj_body in (b1, b2) and (b1 in sc.robot_bodies or b2 in sc.robot_bodies):
            pairs.add((int(c.geom1), int(c.geom2)))
    return pen, pairs


def test_contact_bookkeeping_matches_a_loop_over_the_contacts() -> None:
    sim = simulator()
    seen = []

    def check(k: int) -> None:
        sc = sim.last_scene
        obj_body = next(iter(sc.objects.values()))[0]
        pen, pairs = _contacts(sc, _touch_masks(sc, obj_body))
        ref_pen, ref_pairs = _contacts_by_loop(sc, obj_body)
        assert pen == pytest.approx(ref_pen, abs=0.0) and pairs == ref_pairs, k
        seen.append(len(pairs))

    rep = sim.replay(embodiment("panda"), trajectory("panda"), demo(0), on_frame=check)
    assert rep.success, rep.reason
    assert max(seen) >= 2  # the fingers touched the box in some frames, so the pair sets were not all empty


def test_scene_solves_without_islands_and_reports_as_with_them() -> None:
    sim = simulator()
    emb, traj = embodiment("ur5e"), trajectory("ur5e", 1)
    rep = sim.replay(emb, traj, demo(1))
    m = sim.last_scene.model
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_ISLAND
    m.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_ISLAND)  # the cached scene, islands back on
    try:
        with_islands = sim.replay(emb, traj, demo(1))
    finally:
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_ISLAND
    assert rep.success and with_islands.success
    assert rep.grasp_frames == with_islands.grasp_frames and rep.dropped == with_islands.dropped
    assert rep.object_pos_error == pytest.approx(with_islands.object_pos_error, abs=1e-3)
    assert rep.max_penetration == pytest.approx(with_islands.max_penetration, abs=5e-4)


def test_object_geometry_is_cached_by_mesh_content() -> None:
    obj = demo(0).objects[0]
    g1, g2 = object_geometry(obj), object_geometry(obj)
    assert g1 is g2
    assert not g1.pieces[0].flags.writeable
    with pytest.raises(ValueError):
        g1.pieces[0][0, 0] = 1.0
    bigger = object_geometry(dataclasses.replace(obj, scale=2.0))  # other vertex bytes: its own entry
    assert bigger is not g1 and bigger.half_extent == pytest.approx(2.0 * g1.half_extent)
    np.testing.assert_allclose(np.sort(bigger.pieces[0], axis=0), 2.0 * np.sort(g1.pieces[0], axis=0))
