"""Seeded visual randomization of a replay's rendered views: textures, lights, distractor clutter, camera jitter.

The edits go into a render-only copy of the scene (:mod:`rwsdk_mujoco.visual_copy`), never into the model the
physics steps, so a replay's result is the same with or without them. From ``np.random.default_rng(seed)``,
in a fixed order:

* table: a 2-D texture (checker, gradient or flat with random marks) in two random colours, random repeat;
* background: a skybox gradient between two random colours;
* lights: ``lights`` spot / directional lights above the table (azimuth U(0, 2 pi), elevation
  U(35, 80) deg, distance U(1.2, 2.2) m from the table centre, aimed at it), diffuse colour = intensity
  U(light_intensity) x a tint with channels U(0.75, 1); the headlight U(0.1, 0.4) diffuse, U(0.05, 0.2) ambient;
* distractors: ``distractors`` boxes / cylinders / spheres (half sizes U(size_range) [m]) resting on the table;
* cameras: every camera moved by N(0, camera_pos_std) [m] per axis and turned by N(0, camera_rot_std) [rad]
  about a random axis.

Distractor placement (rejection sampling, up to ``tries`` positions each): the footprint lies inside the table
top at least ``margin`` from its edge and is ``margin`` clear of every other distractor's footprint; the
distractor's bounding sphere is ``margin`` clear of the swept volume. The swept volume is a conservative bound:
the bounding spheres (``geom_rbound``) of every robot geom at every trajectory frame (forward kinematics of the
scene model with the trajectory's joints) and of every object geom at every demo object pose, each sphere
grown by half the largest frame-to-frame motion of its centre (the motion between frames). A distractor that
finds no free place is left out with a :class:`UserWarning`; :attr:`RandomizedView.edits` lists what was placed.
Same seed and scene -> the same XML (:meth:`RandomizedView.xml`) and the same pixels on one GL backend.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from rwsdk.errors import ValidationError
from rwsdk_mujoco.visual_copy import VisualCopy, visual_copy

SHAPES = ("box", "cylinder", "sphere")


@dataclass(frozen=True)
class VisualRandomization:
    """What to randomize and how much (see the module docstring); ``seed`` picks one draw."""

    seed: int = 0
    table: bool = True
    background: bool = True
    lights: int = 2
    light_intensity: tuple[float, float] = (0.35, 0.8)
    distractors: int = 4
    size_range: tuple[float, float] = (0.015, 0.04)  # [m] half sizes
    spread: float = 0.55  # [m] distractors within this radius of the table centre
    margin: float = 0.03  # [m] clearance from the swept volume, each other and the table edge
    camera_pos_std: float = 0.01  # [m]
    camera_rot_std: float = 0.02  # [rad]
    tries: int = 200

    def __post_init__(self) -> None:
        def bad(field: str, expected: str) -> ValidationError:
            return ValidationError(f"VisualRandomization.{field}", expected, repr(getattr(self, field)))

        if not isinstance(self.seed, (int, np.integer)) or isinstance(self.seed, bool) or self.seed < 0:
            raise bad("seed", "an integer >= 0")
        for f in ("lights", "distractors", "tries"):
            v = getattr(self, f)
            if not isinstance(v, int) or isinstance(v, bool) or v < 0:
                raise bad(f, "an integer >= 0")
        for f in ("light_intensity", "size_range"):
            lo_hi = tuple(getattr(self, f))
            if len(lo_hi) != 2 or not 0 < lo_hi[0] <= lo_hi[1]:
                raise bad(f, "(low, high) with 0 < low <= high")
            object.__setattr__(self, f, (float(lo_hi[0]), float(lo_hi[1])))
        for f in ("spread", "margin", "camera_pos_std", "camera_rot_std"):
            if not isinstance(getattr(self, f), (int, float)) or not getattr(self, f) >= 0:
                raise bad(f, "a number >= 0")

    @classmethod
    def of(cls, value: Any) -> VisualRandomization:
        """From a seed (int), a dict of fields or an instance; ValidationError for anything else."""
        if isinstance(value, cls):
            return value
        if isinstance(value, dict):
            unknown = set(value) - {f.name for f in dataclasses.fields(cls)}
            if unknown:
                raise ValidationError("visual randomization options", f"fields of {cls.__name__}", repr(sorted(unknown)))
            return cls(**value)
        if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
            return cls(seed=int(value))
        raise ValidationError("visual randomization", "a seed (int), a dict of options or VisualRandomization", repr(value))


def _sphere_track(centres: np.ndarray, radius: float) -> np.ndarray:
    """(T, 3) centres [m] of one bounding sphere -> (T, 4) spheres grown by half the largest step."""
    step = float(np.linalg.norm(np.diff(centres, axis=0), axis=1).max()) if len(centres) > 1 else 0.0
    return np.column_stack([centres, np.full(len(centres), radius + 0.5 * step)])


def swept_spheres(scene: Any, trajectory: Any = None, demo: Any = None) -> np.ndarray:
    """(N, 4) spheres (centre [m], radius [m]) bounding the robot over ``trajectory`` and the objects over ``demo``.

    Without a trajectory the robot's current pose in ``scene.data`` is used.
    """
    import mujoco

    from rwsdk_mujoco.episode import set_joint_positions

    m = scene.model
    kin = mujoco.MjData(m)
    kin.qpos[:] = scene.data.qpos
    kin.ctrl[:] = scene.data.ctrl
    rows = np.asarray(trajectory.q, float) if trajectory is not None else [None]
    robot = [g for g in range(m.ngeom) if int(m.geom_bodyid[g]) in scene.robot_bodies]
    track = np.empty((len(rows), len(robot), 3))
    shadow = dataclasses.replace(scene, data=kin)
    for k, row in enumerate(rows):
        if row is not None:
            set_joint_positions(shadow, row)
        mujoco.mj_kinematics(m, kin)
        track[k] = kin.geom_xpos[robot]
    out = [_sphere_track(track[:, i], float(m.geom_rbound[g])) for i, g in enumerate(robot)]
    for obj in () if demo is None else demo.objects:
        if obj.name not in scene.objects:
            continue
        body = scene.objects[obj.name][0]
        poses = obj.poses[np.asarray(obj.valid, bool)]
        for g in np.flatnonzero(m.geom_bodyid == body):
            centres = poses[:, :3, :3] @ m.geom_pos[g] + poses[:, :3, 3]
            out.append(_sphere_track(centres, float(m.geom_rbound[g])))
    return np.concatenate(out)


def _table(scene: Any) -> tuple[np.ndarray, np.ndarray]:
    """Centre (3,) of the table top surface and its half sizes (2,) [m] from the scene model's ``table_top`` geom."""
    import mujoco

    m = scene.model
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "table_top")
    if g < 0:
        raise ValidationError("randomize scene", "a scene with a 'table_top' geom (rwsdk_mujoco.scene)", "none")
    kin = mujoco.MjData(m)
    mujoco.mj_kinematics(m, kin)  # the table is static: its pose does not depend on the state
    centre = kin.geom_xpos[g] + np.array([0.0, 0.0, m.geom_size[g][2]])
    return centre, np.asarray(m.geom_size[g][:2], float)


def _colour(rng: np.random.Generator) -> list[float]:
    return rng.uniform(0.05, 0.95, 3).tolist()


def _place(rng: np.random.Generator, r: VisualRandomization, top: np.ndarray, half: np.ndarray, swept: np.ndarray) -> list[dict]:
    placed: list[dict] = []
    for i in range(r.distractors):
        shape = SHAPES[int(rng.integers(len(SHAPES)))]
        a, b, c = (float(v) for v in rng.uniform(*r.size_range, 3))
        size = {"box": [a, b, c], "cylinder": [a, c, 0.0], "sphere": [a, 0.0, 0.0]}[shape]
        foot = float(np.hypot(a, b)) if shape == "box" else float(a)
        hz = c if shape != "sphere" else a
        bound = float(np.hypot(foot, hz))
        rgba, yaw = [*_colour(rng), 1.0], float(rng.uniform(0, 2 * np.pi))
        for _ in range(r.tries):
            rad, ang = r.spread * np.sqrt(rng.uniform()), rng.uniform(0, 2 * np.pi)
            xy = top[:2] + rad * np.array([np.cos(ang), np.sin(ang)])
            if (np.abs(xy - top[:2]) + foot + r.margin > half).any():
                continue  # over the table edge
            if any(np.hypot(*(xy - p["pos"][:2])) < foot + p["footprint"] + r.margin for p in placed):
                continue
            centre = np.array([*xy, top[2] + hz])
            if len(swept) and (np.linalg.norm(swept[:, :3] - centre, axis=1) - swept[:, 3]).min() < bound + r.margin:
                continue
            placed.append({"name": f"distractor{i}", "shape": shape, "size": size, "pos": centre.tolist(), "yaw": yaw,
                           "rgba": rgba, "footprint": foot})  # fmt: skip
            break
    if len(placed) < r.distractors:
        warnings.warn(
            f"visual randomization (seed {r.seed}): {len(placed)} of {r.distractors} distractors found a free place",
            UserWarning, stacklevel=3,
        )  # fmt: skip
    return placed


def _jitter(rng: np.random.Generator, r: VisualRandomization, quat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(dpos (3,) [m], new quat (4,) w, x, y, z) for a camera at local orientation ``quat``."""
    import mujoco

    dpos = rng.normal(0.0, r.camera_pos_std, 3)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = float(rng.normal(0.0, r.camera_rot_std))
    dq, out = np.empty(4), np.empty(4)
    mujoco.mju_axisAngle2Quat(dq, axis, angle)
    mujoco.mju_mulQuat(out, np.asarray(quat, float), dq)
    return dpos, out


def sample_edits(r: VisualRandomization, scene: Any, swept: np.ndarray, cameras: list[tuple[str, np.ndarray]]) -> dict[str, Any]:
    """The JSON-ready edits of draw ``r.seed`` for ``scene``: table, background, lights, distractors, cameras."""
    rng = np.random.default_rng(r.seed)
    top, half = _table(scene)
    builtin = ("checker", "gradient", "flat")[int(rng.integers(3))]
    mark = ("none", "edge", "cross", "random")[int(rng.integers(4))]
    edits: dict[str, Any] = {"seed": int(r.seed)}
    table = {"builtin": builtin, "mark": mark, "rgb1": _colour(rng), "rgb2": _colour(rng), "markrgb": _colour(rng),
             "random": float(rng.uniform(0.0, 0.05)), "repeat": float(rng.uniform(2.0, 8.0))}  # fmt: skip
    sky = {"rgb1": _colour(rng), "rgb2": _colour(rng)}
    lights = []
    for _ in range(r.lights):
        az, el, dist = rng.uniform(0, 2 * np.pi), np.radians(rng.uniform(35, 80)), rng.uniform(1.2, 2.2)
        pos = top + dist * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        diffuse = rng.uniform(*r.light_intensity) * rng.uniform(0.75, 1.0, 3)
        kind = "spot" if rng.uniform() < 0.5 else "directional"
        lights.append({"type": kind, "pos": pos.tolist(), "dir": ((top - pos) / dist).tolist(), "diffuse": diffuse.tolist()})
    head = {"diffuse": float(rng.uniform(0.1, 0.4)), "ambient": float(rng.uniform(0.05, 0.2))}
    edits.update(table=table if r.table else None, background=sky if r.background else None, lights=lights, headlight=head)
    edits["distractors"] = _place(rng, r, top, half, swept)
    cams = {}
    for name, quat in cameras:
        dpos, q = _jitter(rng, r, quat)
        cams[name] = {"dpos": dpos.tolist(), "quat": q.tolist()}
    edits["cameras"] = cams
    return edits


def apply_edits(vc: VisualCopy, edits: dict[str, Any]) -> None:
    """Write ``edits`` (from :func:`sample_edits`) into the copy's MjSpec (before it is compiled)."""
    import mujoco

    spec = vc.spec
    if edits["table"] is not None:
        t = edits["table"]
        builtin = getattr(mujoco.mjtBuiltin, f"mjBUILTIN_{t['builtin'].upper()}")
        spec.add_texture(
            name="rand_table", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=builtin, rgb1=t["rgb1"], rgb2=t["rgb2"],
            mark=getattr(mujoco.mjtMark, f"mjMARK_{t['mark'].upper()}"), markrgb=t["markrgb"], random=t["random"],
            width=128, height=128,
        )  # fmt: skip
        mat = spec.add_material(name="rand_table", texrepeat=[t["repeat"], t["repeat"]], texuniform=True)
        mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "rand_table"
        geom = spec.geom("vc_table_top")
        geom.material, geom.rgba = "rand_table", [1.0, 1.0, 1.0, 1.0]
    if edits["background"] is not None:
        s = edits["background"]
        spec.add_texture(name="rand_sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
                         rgb1=s["rgb1"], rgb2=s["rgb2"], width=256, height=256)  # fmt: skip
    for i, light in enumerate(edits["lights"]):
        kind = mujoco.mjtLightType.mjLIGHT_SPOT if light["type"] == "spot" else mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
        spec.worldbody.add_light(name=f"rand_light{i}", type=kind, pos=light["pos"], dir=light["dir"], diffuse=light["diffuse"],
                                 specular=[0.2, 0.2, 0.2], castshadow=i == 0, cutoff=60.0)  # fmt: skip
    spec.visual.headlight.diffuse = [edits["headlight"]["diffuse"]] * 3
    spec.visual.headlight.ambient = [edits["headlight"]["ambient"]] * 3
    for dist in edits["distractors"]:
        kind = getattr(mujoco.mjtGeom, f"mjGEOM_{dist['shape'].upper()}")
        half = 0.5 * dist["yaw"]
        spec.worldbody.add_geom(name=f"rand_{dist['name']}", type=kind, size=dist["size"], pos=dist["pos"], rgba=dist["rgba"],
                                quat=[np.cos(half), 0.0, 0.0, np.sin(half)], contype=0, conaffinity=0)  # fmt: skip
    for cam in spec.cameras:
        j = edits["cameras"].get(cam.name)
        if j is not None:
            cam.pos, cam.quat = (np.asarray(cam.pos) + j["dpos"]).tolist(), j["quat"]


class RandomizedView:
    """A randomized render-only copy of ``scene``; :meth:`sync` it to the scene's data before each render.

    Args:
        scene: the :class:`rwsdk_mujoco.scene.Scene` of the replay (model and data are only read).
        randomization: a :class:`VisualRandomization`, a seed or a dict of its fields.
        trajectory, demo: the replay's trajectory and demo (the swept volume the distractors keep clear of).

    Attributes:
        model, data: the compiled randomized copy (render these).
        edits: the JSON-ready record of what was drawn.
        distractor_geoms: geom ids of the distractors in :attr:`model`.
    """

    def __init__(self, scene: Any, randomization: Any, trajectory: Any = None, demo: Any = None):
        import mujoco

        self.randomization = VisualRandomization.of(randomization)
        self.copy = visual_copy(scene.model)
        cameras = [(c.name, np.asarray(c.quat, float)) for c in self.copy.spec.cameras]
        swept = swept_spheres(scene, trajectory, demo)
        self.edits = sample_edits(self.randomization, scene, swept, cameras)
        apply_edits(self.copy, self.edits)
        self.copy.compile()
        self.model, self.data = self.copy.model, self.copy.data
        names = [f"rand_{d['name']}" for d in self.edits["distractors"]]
        self.distractor_geoms = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in names]
        self.sync(scene.data)

    def sync(self, scene_data: Any) -> None:
        """Pose the copy like the scene in ``scene_data`` (call before each render)."""
        self.copy.sync(scene_data)

    def xml(self) -> str:
        """The MJCF of the randomized copy (``MjSpec.to_xml``)."""
        return self.copy.spec.to_xml()
