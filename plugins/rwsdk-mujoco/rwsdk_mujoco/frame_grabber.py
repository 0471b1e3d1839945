"""Dataset-scale camera frames: one compiled model, GL context and ``mujoco.Renderer`` per worker, reused across episodes.

:class:`FrameGrabber` is what a pipeline worker keeps between episodes. For a plain scene it keeps one renderer per
compiled scene model (the simulator caches those per arm and object), so an episode costs only its frames. For
visual randomization it keeps one :class:`RandomizedTemplate` per scene model and randomization *structure* (table
and background on or off, the number of lights and distractors): the render-only copy is compiled once with every
slot the structure needs, and each episode's draw (:func:`rwsdk_mujoco.randomize.sample_edits`, the same seeded
draw as :class:`rwsdk_mujoco.randomize.RandomizedView`) is written into the compiled ``mjModel``'s fields (light
type / pose / colour, distractor type / size / pose / colour, camera poses, headlight, texture pixels re-uploaded
to the GL context) instead of compiling a new ``MjSpec`` and making a new GL context. The images are the same as a
fresh :class:`RandomizedView` rendered by a fresh renderer (tested pixel for pixel).

``quality``: ``"full"`` is what :func:`rwsdk_mujoco.render.offscreen_renderer` draws (shadows with a map sized for
the image, 4x multisampling); ``"fast"`` keeps the shadows and draws no multisampling (``vis.quality.offsamples =
0``: edges are not anti-aliased, mean pixel difference under 1 / 255); ``"flat"`` draws neither (no shadow pass:
the costliest part of an image of a heavy arm mesh in software GL, and a visibly different picture). Measured in
docs/data_engine.md, "HORA-scale cost" (``benchmarks/render_scale.py``).
"""

from __future__ import annotations

import os
import warnings
from typing import Any

import numpy as np

from rwsdk.errors import ValidationError
from rwsdk_mujoco.randomize import RandomizedView, VisualRandomization, apply_edits, sample_edits, swept_spheres
from rwsdk_mujoco.render import offscreen_renderer
from rwsdk_mujoco.visual_copy import visual_copy

QUALITIES = ("full", "fast", "flat")
HIDDEN_GROUP = 5  # a geom group MuJoCo's default MjvOption does not draw: distractor slots left empty this episode


def make_renderer(model: Any, height: int, width: int, quality: str = "full") -> Any:
    """A ``mujoco.Renderer`` of ``model`` drawing at ``quality`` (see the module docstring).

    Raises:
        ValidationError: ``quality`` is not one of :data:`QUALITIES`.
    """
    import mujoco

    if quality not in QUALITIES:
        raise ValidationError("render quality", f"one of {list(QUALITIES)}", repr(quality))
    samples = int(model.vis.quality.offsamples)
    if quality != "full":
        model.vis.quality.offsamples = 0  # read once, when the GL context's buffers are made
    try:
        r = offscreen_renderer(model, height, width)
    finally:
        model.vis.quality.offsamples = samples  # the model (maybe a cached scene's) is left as it was
    if quality == "flat":
        r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
    return r


def _structure(r: VisualRandomization) -> tuple[Any, ...]:
    return (r.table, r.background, r.lights, r.distractors)


class RandomizedTemplate:
    """The render-only copy of ``scene`` compiled once for randomizations of one structure; :meth:`apply` a draw.

    Args:
        scene: the replay's :class:`rwsdk_mujoco.scene.Scene` (only read).
        randomization: any draw of the structure (its table / background flags and light / distractor counts).
    """

    def __init__(self, scene: Any, randomization: Any):
        import mujoco

        r = VisualRandomization.of(randomization)
        self.structure = _structure(r)
        self.copy = visual_copy(scene.model)
        # copies, not views: apply_edits below turns the spec's cameras, and every draw starts from their first pose
        self._cameras = [(c.name, np.array(c.quat, float)) for c in self.copy.spec.cameras]
        self._cam_pos = {c.name: np.array(c.pos, float) for c in self.copy.spec.cameras}
        with warnings.catch_warnings():  # the slots' own placement may leave some out: they are padded below
            warnings.simplefilter("ignore", UserWarning)
            edits = sample_edits(r, scene, np.zeros((0, 4)), self._cameras)
        have = {d["name"] for d in edits["distractors"]}
        slot = {"name": "", "shape": "sphere", "size": [0.01, 0.0, 0.0], "pos": [0.0, 0.0, -10.0], "yaw": 0.0,
                "rgba": [0.5, 0.5, 0.5, 1.0], "footprint": 0.01}  # fmt: skip
        edits["distractors"] += [{**slot, "name": f"distractor{i}"} for i in range(r.distractors) if f"distractor{i}" not in have]
        apply_edits(self.copy, edits)
        self.copy.compile()
        self.model, self.data = self.copy.model, self.copy.data
        m = self.model
        self._light = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_LIGHT, f"rand_light{i}") for i in range(r.lights)]
        self._geom = {
            f"distractor{i}": mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"rand_distractor{i}") for i in range(r.distractors)
        }
        self._cam = {n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, n) for n, _ in self._cameras}
        self._tex = {n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TEXTURE, n) for n in ("rand_table", "rand_sky")}
        self._mat = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_MATERIAL, "rand_table")

    def draw(self, scene: Any, randomization: Any, trajectory: Any = None, demo: Any = None) -> dict[str, Any]:
        """The edits of draw ``randomization`` (exactly :class:`RandomizedView`'s), not yet applied.

        Raises:
            ValidationError: the randomization has another structure than this template.
        """
        r = VisualRandomization.of(randomization)
        if _structure(r) != self.structure:
            raise ValidationError("randomized template", f"table, background, lights, distractors = {self.structure}",
                                  repr(_structure(r)))  # fmt: skip
        return sample_edits(r, scene, swept_spheres(scene, trajectory, demo), self._cameras)

    def _texture(self, name: str, add: Any, context: Any) -> None:
        """Regenerate texture ``name`` with MuJoCo's own builtin generator (``add(spec)`` adds it to an empty spec)."""
        import mujoco

        spec = mujoco.MjSpec()
        add(spec)
        tiny = spec.compile()
        t = self._tex[name]
        a, n = int(self.model.tex_adr[t]), int(self.model.tex_height[t] * self.model.tex_width[t] * self.model.tex_nchannel[t])
        self.model.tex_data[a : a + n] = tiny.tex_data[:n]
        mujoco.mjr_uploadTexture(self.model, context, t)

    def apply(self, edits: dict[str, Any], context: Any) -> None:
        """Write ``edits`` into the compiled model (textures re-uploaded to ``context``, an ``mujoco.MjrContext``)."""
        import mujoco

        m = self.model
        if edits["table"] is not None:
            t = edits["table"]
            builtin = getattr(mujoco.mjtBuiltin, f"mjBUILTIN_{t['builtin'].upper()}")
            mark = getattr(mujoco.mjtMark, f"mjMARK_{t['mark'].upper()}")
            self._texture("rand_table", lambda s: s.add_texture(
                name="rand_table", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=builtin, rgb1=t["rgb1"], rgb2=t["rgb2"],
                mark=mark, markrgb=t["markrgb"], random=t["random"], width=128, height=128), context)  # fmt: skip
            m.mat_texrepeat[self._mat] = [t["repeat"], t["repeat"]]
        if edits["background"] is not None:
            s = edits["background"]
            self._texture("rand_sky", lambda sp: sp.add_texture(
                name="rand_sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
                rgb1=s["rgb1"], rgb2=s["rgb2"], width=256, height=256), context)  # fmt: skip
        for lid, light in zip(self._light, edits["lights"]):
            spot = light["type"] == "spot"
            m.light_type[lid] = mujoco.mjtLightType.mjLIGHT_SPOT if spot else mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
            m.light_pos[lid], m.light_dir[lid], m.light_diffuse[lid] = light["pos"], light["dir"], light["diffuse"]
        m.vis.headlight.diffuse = [edits["headlight"]["diffuse"]] * 3
        m.vis.headlight.ambient = [edits["headlight"]["ambient"]] * 3
        placed = {d["name"]: d for d in edits["distractors"]}
        for name, g in self._geom.items():
            d = placed.get(name)
            if d is None:
                m.geom_group[g] = HIDDEN_GROUP
                continue
            a, b, c = d["size"]
            m.geom_type[g] = getattr(mujoco.mjtGeom, f"mjGEOM_{d['shape'].upper()}")
            m.geom_size[g], m.geom_pos[g], m.geom_rgba[g], m.geom_group[g] = d["size"], d["pos"], d["rgba"], 0
            m.geom_quat[g] = [np.cos(0.5 * d["yaw"]), 0.0, 0.0, np.sin(0.5 * d["yaw"])]
            m.geom_rbound[g] = {"box": np.linalg.norm([a, b, c]), "cylinder": np.hypot(a, b), "sphere": a}[d["shape"]]
        for name, c in self._cam.items():
            j = edits["cameras"].get(name)
            if j is not None:
                m.cam_pos[c], m.cam_quat[c] = self._cam_pos[name] + j["dpos"], j["quat"]


class FrameGrabber:
    """Renders the dataset cameras of many episodes with one renderer per compiled model (keep one per worker).

    Args:
        width, height: image size [px].
        quality: ``"full"``, ``"fast"`` or ``"flat"`` (module docstring).
        max_models: renderers kept at once (least recently used closed first).

    A grabber belongs to the process that made it: after a fork it starts afresh (GL contexts do not survive one).
    """

    def __init__(self, width: int, height: int, quality: str = "full", max_models: int = 4):
        if quality not in QUALITIES:
            raise ValidationError("render quality", f"one of {list(QUALITIES)}", repr(quality))
        if width <= 0 or height <= 0:
            raise ValidationError("FrameGrabber size", "positive width and height [px]", f"{width} x {height}")
        if not isinstance(max_models, int) or isinstance(max_models, bool) or max_models < 1:
            raise ValidationError("FrameGrabber max_models", "an integer >= 1", repr(max_models))
        self.width, self.height, self.quality, self.max_models = int(width), int(height), quality, int(max_models)
        self._entries: dict[Any, tuple[Any, Any, Any]] = {}  # key -> (scene model, template or None, renderer)
        self._pid = os.getpid()
        self._entry: tuple[Any, Any, Any] | None = None
        self.edits: dict[str, Any] | None = None

    def _get(self, key: Any, make: Any) -> tuple[Any, Any, Any]:
        if self._pid != os.getpid():  # forked: the parent's GL contexts are not ours to use or free
            self._entries, self._pid = {}, os.getpid()
        if key in self._entries:
            self._entries[key] = self._entries.pop(key)  # most recently used last
            return self._entries[key]
        while len(self._entries) >= self.max_models:
            old = self._entries.pop(next(iter(self._entries)))
            old[2].close()
        self._entries[key] = make()
        return self._entries[key]

    def begin(self, scene: Any, randomize: Any = None, trajectory: Any = None, demo: Any = None) -> None:
        """Set up the episode replayed in ``scene`` (randomized by ``randomize``: a seed, options or a
        :class:`VisualRandomization`; its edits in :attr:`edits`)."""
        h, w, q = self.height, self.width, self.quality
        if randomize is None:
            self._entry = self._get((id(scene.model), None), lambda: (scene.model, None, make_renderer(scene.model, h, w, q)))
            self.edits = None
            return
        r = VisualRandomization.of(randomize)

        def make() -> tuple[Any, Any, Any]:
            tpl = RandomizedTemplate(scene, r)
            return scene.model, tpl, make_renderer(tpl.model, h, w, q)

        self._entry = self._get((id(scene.model), _structure(r)), make)
        tpl, renderer = self._entry[1], self._entry[2]
        self.edits = tpl.draw(scene, r, trajectory, demo)
        renderer._gl_context.make_current()  # texture uploads go to this renderer's context
        tpl.apply(self.edits, renderer._mjr_context)

    def __len__(self) -> int:
        """Renderers (compiled models with their GL contexts) kept now."""
        return len(self._entries)

    @property
    def renderer(self) -> Any:
        """The ``mujoco.Renderer`` of the current episode (None before :meth:`begin`)."""
        return None if self._entry is None else self._entry[2]

    @property
    def template(self) -> RandomizedTemplate | None:
        """The :class:`RandomizedTemplate` of the current episode (None for a plain scene or before :meth:`begin`)."""
        return None if self._entry is None else self._entry[1]

    def grab(self, scene_data: Any, cameras: tuple[str, ...], option: Any = None, out: Any = None) -> list[np.ndarray]:
        """One (height, width, 3) uint8 image per camera of the current state ``scene_data`` (after :meth:`begin`),
        written into ``out[i]`` (one (height, width, 3) uint8 array per camera) when given, with no other copy."""
        if self._entry is None:
            raise ValidationError("FrameGrabber.grab", "begin(scene, ...) first", "no episode begun")
        _, tpl, r = self._entry
        data = scene_data
        if tpl is not None:
            tpl.copy.sync(scene_data)
            data = tpl.data
        images = []
        for i, cam in enumerate(cameras):
            r.update_scene(data, camera=cam, scene_option=option)
            images.append(r.render(out=None if out is None else out[i]))  # a new array, or out[i] itself
        return images

    def close(self) -> None:
        """Free every renderer (the GL contexts)."""
        if self._pid == os.getpid():
            for _, _, r in self._entries.values():
                r.close()
        self._entries, self._entry = {}, None


__all__ = ["QUALITIES", "FrameGrabber", "RandomizedTemplate", "RandomizedView", "make_renderer"]
