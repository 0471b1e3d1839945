"""The offscreen renderer's shadow map is sized for its images (rwsdk_mujoco.render.shadow_size)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from mujoco_testlib import offscreen_gl_missing
from rwsdk_mujoco import shadow_size


@pytest.mark.parametrize(
    ("width", "height", "edge"),
    [(64, 48, 256), (128, 128, 512), (320, 240, 2048), (640, 480, 4096), (1920, 1080, 4096), (1, 1, 256)],
)
def test_shadow_map_is_four_texels_per_pixel_within_bounds(width: int, height: int, edge: int) -> None:
    assert shadow_size(width, height) == edge
    assert edge & (edge - 1) == 0  # a power of two


SCRIPT = """
import mujoco
from rwsdk_mujoco import offscreen_renderer
model = mujoco.MjModel.from_xml_string(
    "<mujoco><worldbody><light pos='0 0 2' castshadow='true'/><geom type='box' size='.1 .1 .1'/>"
    "<camera name='c' pos='0 -1 0.5' xyaxes='1 0 0 0 0.5 1'/></worldbody></mujoco>"
)
assert model.vis.quality.shadowsize == 4096, model.vis.quality.shadowsize
r = offscreen_renderer(model, 48, 64)
assert model.vis.quality.shadowsize == 256, model.vis.quality.shadowsize
data = mujoco.MjData(model)
mujoco.mj_forward(model, data)
r.update_scene(data, camera="c")
image = r.render()
assert image.shape == (48, 64, 3) and image.max() > 0, (image.shape, image.max())  # it drew the lit box
r.close()
"""


def test_offscreen_renderer_sets_the_model_shadow_size_before_its_context() -> None:
    """In a fresh process (MuJoCo reads MUJOCO_GL once); skipped only where offscreen EGL is absent here."""
    missing = offscreen_gl_missing("egl")
    if missing is not None:
        pytest.skip(f"offscreen OpenGL (egl) unavailable here: {missing}")
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"} | {"MUJOCO_GL": "egl"}
    proc = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
