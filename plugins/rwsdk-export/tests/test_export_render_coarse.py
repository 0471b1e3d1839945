"""``[render] mesh_cell``: dataset frames drawn from a copy of the scene whose visual meshes are vertex-clustered
(rwsdk_export.render.CoarseView). Software OpenGL draws every triangle whatever the image size, so an arm's 150k
visual faces cost the same in a 64 x 48 frame as in a large one; the copy must draw far fewer and look the same."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import rwsdk
from rwsdk.errors import FileFormatError, ValidationError

if os.environ.get("MUJOCO_GL") not in ("egl", "osmesa"):
    pytest.skip("offscreen rendering needs MUJOCO_GL=egl/osmesa before mujoco is imported", allow_module_level=True)


def _frames(model, data, poses, scene, view=None):
    import mujoco
    from rwsdk_mujoco import offscreen_renderer

    r = offscreen_renderer(model, 48, 64)
    opt = mujoco.MjvOption()
    opt.sitegroup[:] = 0
    out = []
    for q in poses:
        for c, adr in scene.qpos_of_column.items():
            scene.data.qpos[adr] = q[c]
        mujoco.mj_forward(scene.model, scene.data)
        if view is not None:
            view.sync(scene.data)
        r.update_scene(data, camera="third_person", scene_option=opt)
        out.append(r.render().astype(int))
    r.close()
    return np.stack(out)


def test_the_coarse_copy_draws_fewer_faces_and_the_same_picture() -> None:
    from rwsdk_export.render import CoarseView

    emb = rwsdk.get_embodiment("ur5e")
    sim = rwsdk.get_plugin("simulator", "mujoco")
    sc = sim.scene(emb, tuple(emb.model.joint_names))
    rng = np.random.default_rng(0)
    lo, hi = emb.model.lower, emb.model.upper
    poses = [np.clip(emb.spec.home + 0.3 * rng.standard_normal(len(lo)), lo, hi) for _ in range(4)]
    view = CoarseView(sc, 0.004)
    before, after = view.faces
    assert after < 0.7 * before, view.faces  # the UR5e's meshes: ~150k visual faces
    full = _frames(sc.model, sc.data, poses, sc)
    coarse = _frames(view.model, view.data, poses, sc, view)
    assert full.std() > 5 and coarse.std() > 5  # pictures, not blank buffers
    diff = np.abs(full - coarse)
    assert diff.mean() < 3.0, diff.mean()  # [0, 255] levels per channel
    assert (diff.max(-1) > 32).mean() < 0.05  # silhouettes move by a fraction of a pixel
    # a grid as coarse as the links themselves changes the picture: the test can tell
    blocky = CoarseView(sc, 0.05)
    assert blocky.faces[1] < after
    assert np.abs(full - _frames(blocky.model, blocky.data, poses, sc, blocky)).mean() > diff.mean()


def test_mesh_cell_is_checked(tmp_path: Path) -> None:
    from rwsdk_export.pipeline import load_config
    from rwsdk_export.render import replay_with_frames

    base = '[input]\nfolder = "."\n[retarget]\nembodiments = ["panda"]\n[export]\nout = "out"\n[render]\n'
    for bad in ("0", "-0.01", "0.5", "true"):
        (tmp_path / "P.toml").write_text(base + f"mesh_cell = {bad}\n")
        with pytest.raises(FileFormatError, match="mesh_cell"):
            load_config(tmp_path / "P.toml")
    (tmp_path / "P.toml").write_text(base + "mesh_cell = 0.004\n")
    assert load_config(tmp_path / "P.toml").render["mesh_cell"] == 0.004
    sim, emb = rwsdk.get_plugin("simulator", "mujoco"), rwsdk.get_embodiment("panda")
    with pytest.raises(ValidationError, match="mesh_cell"):
        replay_with_frames(sim, emb, None, None, mesh_cell=0.004, randomize=1)


def test_render_quality_is_checked_and_reaches_the_renderer(tmp_path: Path) -> None:
    """``[render] quality``: "full" by default, "fast" / "flat" accepted, anything else a FileFormatError naming the
    key; the renderer it makes draws no shadows for "flat" (a different, non-blank picture of the same pose)."""
    import mujoco
    from rwsdk_export.pipeline import load_config
    from rwsdk_export.render import replay_with_frames
    from rwsdk_mujoco import make_renderer

    base = '[input]\nfolder = "."\n[retarget]\nembodiments = ["panda"]\n[export]\nout = "out"\n[render]\n'
    (tmp_path / "P.toml").write_text(base)
    assert load_config(tmp_path / "P.toml").render["quality"] == "full"
    for good in ("fast", "flat"):
        (tmp_path / "P.toml").write_text(base + f'quality = "{good}"\n')
        assert load_config(tmp_path / "P.toml").render["quality"] == good
    for bad in ('"shiny"', "1", '"FULL"'):
        (tmp_path / "P.toml").write_text(base + f"quality = {bad}\n")
        with pytest.raises(FileFormatError, match="quality"):
            load_config(tmp_path / "P.toml")
    sim, emb = rwsdk.get_plugin("simulator", "mujoco"), rwsdk.get_embodiment("panda")
    with pytest.raises(ValidationError, match="quality"):
        replay_with_frames(sim, emb, None, None, quality="shiny")
    sc = sim.scene(emb, tuple(emb.model.joint_names))
    mujoco.mj_forward(sc.model, sc.data)
    images = {}
    for quality in ("full", "flat"):
        r = make_renderer(sc.model, 48, 64, quality)
        r.update_scene(sc.data, camera="third_person")
        images[quality] = r.render().astype(int)
        assert bool(r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW]) == (quality == "full")
        r.close()
    assert images["full"].std() > 5 and images["flat"].std() > 5
    assert np.abs(images["full"] - images["flat"]).mean() > 0.5  # the shadows are gone
