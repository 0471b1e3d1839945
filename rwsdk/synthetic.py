"""Synthetic pick-and-place demos with known grasp and release frames, built from real hand shapes.

The real recordings have few grasps, so tests and the bundled sample need demos whose grasp times
are known. :func:`generate_pick_and_place` makes one in the ``world`` frame (z up, table top at
z = 0): the hand approaches a box lying on the table, closes its fingers, carries the box along a
smooth minimum-jerk path with a lift, puts it down, opens its fingers and retreats.

Finger shapes are real: frames of the 621-frame MediaPipe right-hand recording shipped in
``rwsdk/samples/mediapipe_right_hand/right_hand_keypoints.npy`` (dex-retargeting, MIT). Those
keypoints are wrist-relative in a MANO-convention wrist frame whose axes, read off the data, are:
+z from the wrist towards the middle-finger MCP (exactly on +z in every frame), +y towards the
thumb / index side (index MCP at y = +0.026 m, pinky MCP at y = -0.035 m) and +x the palm normal on
the palm side (``cross(index MCP, pinky MCP)`` is +x within 27 deg, 18 on average, and curling fingertips move
towards it). An open frame (290) is used for approach and retreat, a grasp frame (255, a half-closed
power grasp, or 320, a thumb-index pinch, with ``grasp="finger_only"``) for the hold, and the
shape is linearly blended between them while the fingers close and open. A left hand is the
mirror image (y -> -y) of the right one in the same wrist-frame convention.

While held (frames ``[grasp_frame, release_frame)``) the box moves rigidly with the wrist: its pose
is ``T_world_wrist(t) @ T_wrist_box`` with one fixed ``T_wrist_box``; otherwise it is static. The
segments are ``approach [0, g)``, ``hold [g, r)`` and ``open [r, T)``; ``provenance`` says
``synthetic=True`` and records the generator, seed, every parameter and the real frames used.
"""

from __future__ import annotations

from importlib import resources
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import INDEX_MCP, INDEX_TIP, RING_MCP, THUMB_TIP, WRIST, make_pose, rot_z
from rwsdk.core import HandTrack, HOIDemo, ObjectTrack, Segment
from rwsdk.errors import FileFormatError, ValidationError

HAND_SHAPES_RESOURCE: Final = "samples/mediapipe_right_hand/right_hand_keypoints.npy"
REAL_FRAMES: Final = {"open": 290, "whole_hand": 255, "finger_only": 320}
# reach, close, carry, release, retreat [s], nominal at speed 1; each scaled by U(0.8, 1.25) per seed
PHASE_SECONDS: Final = (1.2, 0.3, 1.5, 0.3, 0.8)
SAMPLES: Final = {
    "pick_and_place": {"seed": 0},
    "pick_and_place_fast": {"seed": 1, "speed": 2.5},
    "pinch_and_place": {"seed": 2, "grasp": "finger_only", "object_size": (0.03, 0.03, 0.05)},
}


def real_hand_shapes() -> NDArray[np.float64]:
    """The 621 real right-hand shapes (621, 21, 3) [m], wrist-relative, MANO wrist frame."""
    ref = resources.files("rwsdk") / HAND_SHAPES_RESOURCE
    try:
        with resources.as_file(ref) as path:
            kp = np.load(path, allow_pickle=False)
    except (FileNotFoundError, OSError, ValueError) as exc:
        raise FileFormatError(f"rwsdk/{HAND_SHAPES_RESOURCE}", f"cannot read the bundled hand shapes ({exc})") from None
    if kp.ndim != 3 or kp.shape[1:] != (21, 3) or not np.isfinite(kp).all():
        raise FileFormatError(f"rwsdk/{HAND_SHAPES_RESOURCE}", f"expected finite (N, 21, 3) keypoints, got shape {kp.shape}")
    return kp.astype(float)


def minimum_jerk(tau: NDArray[np.float64]) -> NDArray[np.float64]:
    """Minimum-jerk profile s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 on [0, 1] (clipped outside)."""
    t = np.clip(tau, 0.0, 1.0)
    return t**3 * (10.0 - 15.0 * t + 6.0 * t**2)


def _hand_orientation(heading: float, pitch: float) -> NDArray[np.float64]:
    """R_world_wrist, palm down: fingers (+z) along the heading, tilted down by ``pitch`` [rad]."""
    f = np.array([np.cos(heading) * np.cos(pitch), np.sin(heading) * np.cos(pitch), -np.sin(pitch)])
    x = np.array([np.cos(heading) * np.sin(pitch), np.sin(heading) * np.sin(pitch), np.cos(pitch)]) * -1.0  # palm normal
    return np.stack([x, np.cross(f, x), f], axis=1)


def _box_mesh(size: tuple[float, float, float]) -> Any:
    import trimesh

    return trimesh.creation.box(extents=size)


def generate_pick_and_place(
    seed: int = 0,
    *,
    side: str = "right",
    fps: float = 30.0,
    duration: float | None = None,
    speed: float = 1.0,
    object_size: tuple[float, float, float] = (0.05, 0.05, 0.08),
    place_offset: tuple[float, float] | None = None,
    lift_height: float | None = None,
    grasp: str = "whole_hand",
    keypoint_noise: float = 0.0,
) -> HOIDemo:
    """One synthetic pick-and-place demo in the world frame (z up, table top at z = 0).

    Args:
        seed: picks the phase durations (nominal :data:`PHASE_SECONDS` x U(0.8, 1.25)), object
            position and yaw, approach heading, start offset, place offset, lift height, carry arc
            and carry yaw, through ``np.random.default_rng(seed)``.
        side: ``"right"`` or ``"left"`` (the mirrored real shapes).
        fps: frame rate [Hz].
        duration: total length [s]; when given it overrides ``speed`` (phases keep their ratios).
        speed: time scale; 2-3 gives fast demos (phases last about 4.1 s / speed).
        object_size: box extents (x, y, z) [m].
        place_offset: horizontal (dx, dy) [m] from pick to place; random 0.08-0.2 m when None.
        lift_height: [m] peak lift of the carry above the straight line; random 0.05-0.1 when None.
        grasp: ``"whole_hand"`` (power grasp over the box) or ``"finger_only"`` (thumb-index pinch).
        keypoint_noise: std [m] of seeded Gaussian noise added to the keypoints (0: none).

    Returns:
        An :class:`HOIDemo` with one hand track (``wrist_pose`` set), one ``box`` object track
        with an embedded trimesh box, segments approach / hold / open and synthetic provenance.
    """
    if side not in ("left", "right"):
        raise ValidationError("generate_pick_and_place.side", "'left' or 'right'", repr(side))
    if grasp not in ("whole_hand", "finger_only"):
        raise ValidationError("generate_pick_and_place.grasp", "'whole_hand' or 'finger_only'", repr(grasp))
    for name, value in (("fps", fps), ("speed", speed), ("duration", 1.0 if duration is None else duration)):
        if not (np.isfinite(value) and value > 0):
            raise ValidationError(f"generate_pick_and_place.{name}", "a positive finite number", repr(value))
    size = tuple(float(v) for v in object_size)
    if len(size) != 3 or not all(0.005 <= v <= 0.3 for v in size):
        raise ValidationError("generate_pick_and_place.object_size", "3 extents in [0.005, 0.3] m", repr(object_size))
    if not (np.isfinite(keypoint_noise) and 0.0 <= keypoint_noise <= 0.05):
        raise ValidationError("generate_pick_and_place.keypoint_noise", "a std in [0, 0.05] m", repr(keypoint_noise))
    rng = np.random.default_rng(seed)
    phases = np.asarray(PHASE_SECONDS) * rng.uniform(0.8, 1.25, len(PHASE_SECONDS))  # per-seed timing
    scale = (duration / phases.sum()) if duration is not None else 1.0 / speed
    bounds = np.concatenate([[0.0], np.cumsum(phases)]) * scale
    n = int(np.floor(bounds[-1] * fps)) + 1
    t = np.arange(n) / fps

    shapes = real_hand_shapes()
    open_kp, grasp_kp = shapes[REAL_FRAMES["open"]].copy(), shapes[REAL_FRAMES[grasp]].copy()
    if side == "left":
        open_kp[:, 1] *= -1.0
        grasp_kp[:, 1] *= -1.0
    if grasp == "whole_hand":  # box centre below the palm centre, along the palm normal (+x)
        g_h = grasp_kp[[WRIST, INDEX_MCP, RING_MCP]].mean(axis=0) + np.array([size[2] / 2 + 0.012, 0.0, 0.0])
        pitch = np.deg2rad(15.0)
    else:  # box centre between thumb tip and index tip
        g_h = 0.5 * (grasp_kp[THUMB_TIP] + grasp_kp[INDEX_TIP])
        pitch = np.deg2rad(40.0)

    obj_xy = np.array([0.4, 0.0]) + rng.uniform(-0.08, 0.08, 2)
    obj_yaw = rng.uniform(-np.pi, np.pi)
    heading = rng.uniform(-0.6, 0.6)  # the hand reaches roughly along world +x
    if place_offset is None:
        ang, dist = rng.uniform(-np.pi, np.pi), rng.uniform(0.08, 0.2)
        place = np.array([np.cos(ang), np.sin(ang)]) * dist
    else:
        place = np.asarray(place_offset, dtype=float)
        if place.shape != (2,) or not np.isfinite(place).all() or np.linalg.norm(place) > 0.3:
            raise ValidationError(
                "generate_pick_and_place.place_offset", "(dx, dy) [m], finite, at most 0.3 m long", repr(place_offset)
            )
    lift = rng.uniform(0.05, 0.1) if lift_height is None else float(lift_height)
    arc = rng.uniform(-0.05, 0.05)  # lateral bulge of the carry path [m]
    carry_yaw = rng.uniform(-0.5, 0.5)  # [rad] rotation of hand and box during the carry
    start_off = (
        np.array([-0.18 * np.cos(heading), -0.18 * np.sin(heading), 0.0])
        + np.r_[rng.uniform(-0.05, 0.05, 2), rng.uniform(0.1, 0.16)]
    )

    c_pick = np.array([*obj_xy, size[2] / 2])
    c_place = c_pick + np.array([*place, 0.0])
    R0 = _hand_orientation(heading, pitch)
    T_w_o0 = make_pose(rot_z(np.array(obj_yaw)), c_pick)

    phase = [(t - bounds[i]) / (bounds[i + 1] - bounds[i]) for i in range(5)]
    minjerk_xy = minimum_jerk(phase[0])
    s_reach_z = minimum_jerk((phase[0] - 0.3) / 0.7)  # descend in the second part of the reach
    s_carry, s_back = minimum_jerk(phase[2]), minimum_jerk(phase[4])
    lateral = np.array([-place[1], place[0], 0.0]) / max(np.linalg.norm(place), 1e-9)
    c = c_pick + np.outer(1.0 - minjerk_xy, start_off * [1, 1, 0]) + np.outer(1.0 - s_reach_z, start_off * [0, 0, 1])
    carrying = t >= bounds[2]
    c_carry = (
        c_pick
        + np.outer(s_carry, c_place - c_pick)
        + np.outer(lift * np.sin(np.pi * s_carry), [0, 0, 1])
        + np.outer(arc * np.sin(np.pi * s_carry), lateral)
    )
    c = np.where(carrying[:, None], c_carry, c)
    c = c + np.outer(s_back, np.array([-0.08 * np.cos(heading + carry_yaw), -0.08 * np.sin(heading + carry_yaw), 0.12]))
    psi = carry_yaw * s_carry
    R = rot_z(psi) @ R0
    p = c - np.einsum("tij,j->ti", R, g_h)
    T_w_h = make_pose(R, p)

    closing = np.clip(phase[1], 0.0, 1.0) - np.clip(phase[3], 0.0, 1.0)  # 0 open ... 1 grasp shape
    kp_h = (1.0 - closing)[:, None, None] * open_kp + closing[:, None, None] * grasp_kp
    kp_w = np.einsum("tij,tkj->tki", R, kp_h) + p[:, None, :]
    if keypoint_noise > 0:
        kp_w = kp_w + rng.normal(0.0, keypoint_noise, kp_w.shape)

    g = int(np.searchsorted(t, bounds[2] - 1e-9))  # first frame of the hold (fingers closed)
    r = int(np.searchsorted(t, bounds[3] - 1e-9))  # first frame after the hold (box at rest)
    T_h_o = np.linalg.inv(make_pose(R0, c_pick - R0 @ g_h)) @ T_w_o0  # from the hand pose at carry start (s = 0)
    obj = np.repeat(T_w_o0[None], n, axis=0)
    obj[g:] = T_w_h[g:] @ T_h_o
    obj[r:] = obj[r]  # at rest where the carry ended: (R_z(carry_yaw + obj_yaw), c_place)
    hand = HandTrack(side, t, kp_w, wrist_pose=T_w_h)
    box = ObjectTrack("box", t, obj, mesh=_box_mesh(size), tags=("box",))
    segments = (Segment("approach", 0, g, side, "box"), Segment("hold", g, r, side, "box"), Segment("open", r, n, side, "box"))
    params = {
        "side": side,
        "fps": fps,
        "duration": duration,
        "speed": speed,
        "object_size": list(size),
        "place_offset": place.tolist(),
        "lift_height": lift,
        "grasp": grasp,
        "keypoint_noise": keypoint_noise,
    }
    provenance = {
        "synthetic": True,
        "generator": "rwsdk.synthetic.generate_pick_and_place",
        "seed": int(seed),
        "parameters": params,
        "real_frames": {"open": REAL_FRAMES["open"], "grasp": REAL_FRAMES[grasp]},
        "real_source": f"rwsdk/{HAND_SHAPES_RESOURCE} (dex-retargeting, MIT; MANO wrist frame, mirrored for left)"
        if side == "left"
        else f"rwsdk/{HAND_SHAPES_RESOURCE} (dex-retargeting, MIT; MANO wrist frame)",
        "grasp_frame": g,
        "release_frame": r,
        "gesture": grasp,
        "phase_bounds_s": bounds.tolist(),
        "licence": "synthetic motion: Apache-2.0 (rwsdk); hand shapes: MIT (dex-retargeting)",
    }
    return HOIDemo(
        t,
        hands=(hand,),
        objects=(box,),
        segments=segments,
        task="pick up the box and place it",
        frame="world",
        provenance=provenance,
    )


def load_sample(name: str = "pick_and_place") -> HOIDemo:
    """A bundled synthetic sample demo, generated deterministically (see :data:`SAMPLES`)."""
    if name not in SAMPLES:
        raise ValidationError("load_sample.name", "one of " + ", ".join(repr(k) for k in SAMPLES), repr(name))
    return generate_pick_and_place(**SAMPLES[name])  # type: ignore[arg-type]
