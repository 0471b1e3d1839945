"""rwsdk_mujoco.frame_grabber: one renderer per compiled scene kept across episodes draws exactly what a fresh
offscreen renderer (plain scene) or a fresh RandomizedView + renderer (randomized) draws, episode after episode."""

from __future__ import annotations

import copy
import os
import warnings
from typing import Any

import numpy as np
import pytest
from mujoco_testlib import demo, embodiment, simulator, trajectory

from rwsdk.errors import ValidationError

if os.environ.get("MUJOCO_GL") not in ("egl", "osmesa"):
    pytest.skip("offscreen rendering needs MUJOCO_GL=egl/osmesa before mujoco is imported", allow_module_level=True)

CAMERAS = ("third_person", "wrist")
H, W = 96, 128


@pytest.fixture(scope="module")
def replayed() -> dict[str, Any]:
    """Panda's replay of the generated pick-and-place: the scene and copies of its MjData at four frames."""
    arm = "panda"
    traj, sim = trajectory(arm), simulator()
    keep = {0, traj.num_frames // 3, 2 * traj.num_frames // 3, traj.num_frames - 1}
    states: list[Any] = []

    def on_frame(k: int) -> None:
        if k in keep:
            states.append(copy.copy(sim.last_scene.data))

    sim.replay(embodiment(arm), traj, demo(), on_frame=on_frame)
    assert len(states) == len(keep)
    return {"scene": sim.last_scene, "states": states, "trajectory": traj, "sim": sim}


def _option() -> Any:
    import mujoco

    opt = mujoco.MjvOption()
    opt.sitegroup[:] = 0
    return opt


def _fresh(scene: Any, states: list[Any], randomize: Any = None, traj: Any = None) -> tuple[np.ndarray, Any]:
    """What the render paths drew before the grabber: a new view and renderer for the episode."""
    from rwsdk_mujoco import RandomizedView, offscreen_renderer

    view = None if randomize is None else RandomizedView(scene, randomize, traj, demo())
    r = offscreen_renderer(scene.model if view is None else view.model, H, W)
    out = []
    for d in states:
        if view is not None:
            view.sync(d)
        for cam in CAMERAS:
            r.update_scene(d if view is None else view.data, camera=cam, scene_option=_option())
            out.append(r.render().copy())
    r.close()
    return np.stack(out), None if view is None else view.edits


def _grabbed(grabber: Any, scene: Any, states: list[Any], randomize: Any = None, traj: Any = None) -> np.ndarray:
    grabber.begin(scene, randomize, traj, demo())
    return np.stack([im.copy() for d in states for im in grabber.grab(d, CAMERAS, _option())])


def test_plain_scene_frames_equal_a_fresh_renderer_and_fill_out(replayed: dict[str, Any]) -> None:
    from rwsdk_mujoco.frame_grabber import FrameGrabber

    scene, states = replayed["scene"], replayed["states"]
    expected, _ = _fresh(scene, states)
    g = FrameGrabber(W, H)
    try:
        for _ in range(2):  # the second episode reuses the first one's renderer
            assert np.array_equal(_grabbed(g, scene, states), expected)
        assert len(g) == 1
        out = [np.zeros((H, W, 3), np.uint8) for _ in CAMERAS]
        images = g.grab(states[-1], CAMERAS, _option(), out=out)
        assert all(a is b for a, b in zip(images, out))
        assert np.array_equal(np.stack(out), expected[-len(CAMERAS) :])
    finally:
        g.close()
    assert expected.std() > 10  # a picture, not a blank frame


def test_randomized_frames_equal_a_fresh_randomized_view_episode_after_episode(replayed: dict[str, Any]) -> None:
    """One grabber, five episodes: two draws of the default structure, one without table / background textures and
    with three lights, one crowded (distractor slots left empty), the first draw again; each is pixel for pixel a
    fresh RandomizedView's picture, with the same edits."""
    from rwsdk_mujoco.frame_grabber import FrameGrabber

    scene, states, traj = replayed["scene"], replayed["states"], replayed["trajectory"]
    crowded = {"seed": 11, "distractors": 8, "size_range": (0.06, 0.09), "tries": 20}
    draws = [3, 7, {"seed": 5, "lights": 3, "table": False, "background": False, "distractors": 2}, crowded, 3]
    g = FrameGrabber(W, H)
    seen = []
    try:
        for r in draws:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # the crowded table leaves distractors out
                expected, edits = _fresh(scene, states, r, traj)
                got = _grabbed(g, scene, states, r, traj)
            assert g.edits == edits
            assert np.array_equal(got, expected), f"draw {r}: {int((got != expected).any(-1).sum())} pixels differ"
            seen.append(expected)
        assert len(g) == 3  # one compiled template per structure: 3, 7 and the last 3 shared one
    finally:
        g.close()
    assert not np.array_equal(seen[0], seen[1])  # two draws, two pictures
    assert np.array_equal(seen[0], seen[4])


def test_crowded_draw_hides_the_empty_slots(replayed: dict[str, Any]) -> None:
    from rwsdk_mujoco.frame_grabber import HIDDEN_GROUP, FrameGrabber

    scene, traj = replayed["scene"], replayed["trajectory"]
    g = FrameGrabber(W, H)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            g.begin(scene, {"seed": 11, "distractors": 8, "size_range": (0.06, 0.09), "tries": 20}, traj, demo())
        placed = len(g.edits["distractors"])
        tpl = g.template
        hidden = [n for n, gid in tpl._geom.items() if tpl.model.geom_group[gid] == HIDDEN_GROUP]
        assert 0 < placed < 8 and len(hidden) == 8 - placed
    finally:
        g.close()


def test_least_recently_used_renderer_is_closed_and_rebuilt(replayed: dict[str, Any]) -> None:
    """``max_models=1``: alternating a plain and a randomized episode rebuilds each one's renderer, same pictures."""
    from rwsdk_mujoco.frame_grabber import FrameGrabber

    scene, states, traj = replayed["scene"], replayed["states"], replayed["trajectory"]
    plain, _ = _fresh(scene, states[:1])
    randomized, _ = _fresh(scene, states[:1], 7, traj)
    g = FrameGrabber(W, H, max_models=1)
    try:
        for _ in range(2):
            assert np.array_equal(_grabbed(g, scene, states[:1]), plain)
            assert np.array_equal(_grabbed(g, scene, states[:1], 7, traj), randomized)
            assert len(g) == 1
    finally:
        g.close()


def test_fast_drops_only_multisampling_and_flat_the_shadows_too(replayed: dict[str, Any]) -> None:
    import mujoco
    from rwsdk_mujoco.frame_grabber import FrameGrabber

    scene, states = replayed["scene"], replayed["states"]
    samples = int(scene.model.vis.quality.offsamples)
    images, flags = {}, {}
    for q in ("full", "fast", "flat"):
        g = FrameGrabber(W, H, q)
        try:
            images[q] = _grabbed(g, scene, states).astype(int)
            flags[q] = int(g.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW])
        finally:
            g.close()
    assert scene.model.vis.quality.offsamples == samples  # the cached scene model is left as it was
    assert flags == {"full": 1, "fast": 1, "flat": 0}
    fast, flat = np.abs(images["fast"] - images["full"]), np.abs(images["flat"] - images["full"])
    assert 0 < fast.mean() < 2.0, fast.mean()  # [0, 255] levels: edges only
    assert flat.mean() > 3 * fast.mean(), (flat.mean(), fast.mean())  # the shadows are gone
    lit = (images["flat"] - images["fast"]).sum(-1)
    assert (lit > 30).sum() > 20 * (lit < -30).sum()  # where they differ, no shadow means brighter


def test_bad_input_is_a_typed_error(replayed: dict[str, Any]) -> None:
    from rwsdk_mujoco.frame_grabber import FrameGrabber, RandomizedTemplate, make_renderer

    with pytest.raises(ValidationError, match="render quality"):
        FrameGrabber(W, H, "medium")
    with pytest.raises(ValidationError, match="FrameGrabber size"):
        FrameGrabber(0, H)
    with pytest.raises(ValidationError, match="max_models"):
        FrameGrabber(W, H, max_models=0)
    with pytest.raises(ValidationError, match="begin"):
        FrameGrabber(W, H).grab(replayed["states"][0], CAMERAS)
    with pytest.raises(ValidationError, match="render quality"):
        make_renderer(replayed["scene"].model, H, W, "best")
    tpl = RandomizedTemplate(replayed["scene"], 3)
    with pytest.raises(ValidationError, match="randomized template"):
        tpl.draw(replayed["scene"], {"seed": 3, "lights": 1})
