"""The frame columns of a LeRobot export: which features a dataset has, their specs, and each episode's arrays.

A dataset has one set of features for all its episodes (LeRobot's fixed schema), so :func:`dataset_layout` decides
once what every episode can fill: the simulated state where every episode carries its replay's
(:attr:`rwsdk_export.Episode.replay_state`), the robot base pose where every trajectory records it, one 7-column
slot per object name and one keypoint block per hand side seen in any episode (NaN with a ``valid`` flag where an
episode lacks it or its tracker marked the frame invalid), success / reward where every episode was replayed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import matrix_to_quat_wxyz
from rwsdk_export.episode import Episode, episode_arrays
from rwsdk_export.lerobot_video import PIX_FMT

POSE = ["x", "y", "z", "qw", "qx", "qy", "qz"]
KEYPOINTS = 21
SOURCE_TIME = "source_timestamp"  # [s] since the demo's first frame: the demo time each frame plays (retimed arms)
INDEX_FEATURES = ("timestamp", "frame_index", "episode_index", "index", "task_index")
CANONICAL = "canonical (z up, the demo's canonical action frame; rwsdk.canonicalize)"


@dataclass(frozen=True)
class Layout:
    """What every episode of a dataset fills (see the module docstring)."""

    joint_names: tuple[str, ...]
    state_source: str  # "replay" (simulated q, qd) or "planned" (the trajectory's q)
    velocity_source: str  # "replay", "trajectory" (its qd) or "finite differences of q"
    base_pose: bool
    objects: tuple[str, ...]
    objects_source: str  # where the object poses come from (Episode.objects_source of every episode)
    hand_sides: tuple[str, ...]
    mano_widths: dict[str, int]  # side -> MANO pose width P, where every track of that side carries one
    cameras: tuple[str, ...]
    camera_params: bool
    replayed: bool
    left_out: dict[str, str]


def dataset_layout(eps: list[Episode]) -> Layout:
    """The features the episodes share. ``observation.state`` is the simulated q only when every episode has it
    (one meaning per dataset); otherwise the planned q, and ``left_out`` (``meta/rwsdk.json``) says why."""
    with_state = [ep.replay_state.get("q") is not None for ep in eps]
    left_out: dict[str, str] = {}
    replay = all(with_state)
    if not replay:
        missing = [ep.episode_id for ep, w in zip(eps, with_state) if not w]
        left_out["observation.state"] = (
            f"the planned q: {len(missing)} of {len(eps)} episodes have no recorded replay state (e.g. {missing[0]!r})"
        )
    elif any(np.isnan(ep.replay_state["q"]).any() for ep in eps):
        replay, left_out["observation.state"] = False, "the planned q: the replay did not simulate every joint column"
    if replay:
        vel = "replay"
    elif all(ep.trajectory.qd is not None for ep in eps):
        vel = "trajectory"
    else:
        vel = "finite differences of q"
    base = all(ep.trajectory.metadata.get("base_pose") is not None for ep in eps)
    if not base:
        left_out["observation.base_pose"] = "not every trajectory records metadata['base_pose']"
    objects = tuple(dict.fromkeys(o.name for ep in eps for o in ep.objects))
    sides = tuple(s for s in ("left", "right") if any(h.side == s for ep in eps for h in ep.demo.hands))
    mano: dict[str, int] = {}
    for side in sides:
        tracks = [h for ep in eps for h in ep.demo.hands if h.side == side]
        widths = {None if h.mano_pose is None else h.mano_pose.shape[1] for h in tracks}
        if len(widths) == 1 and None not in widths:
            mano[side] = int(widths.pop())
        elif any(h.mano_pose is not None for h in tracks):
            left_out[f"observation.human.{side}_hand.mano_pose"] = f"MANO pose widths differ across episodes: {widths}"
    cams = tuple(eps[0].frames)
    params = bool(cams) and all(f"camera/{c}/pose" in ep.replay_state for ep in eps for c in cams)
    if cams and not params:
        left_out["observation.camera"] = "not every episode recorded its cameras in the replay"
    replayed = all(ep.report is not None for ep in eps)
    if not replayed:
        left_out["next.success"] = left_out["next.reward"] = "not every episode has a replay report"
    return Layout(
        tuple(eps[0].trajectory.joint_names),
        "replay" if replay else "planned",
        vel,
        base,
        objects,
        _objects_source(eps),
        sides,
        mano,
        cams,
        params,
        replayed,
        left_out,
    )


OBJECT_SOURCES = {
    "trajectory": "the trajectory's objects (RobotTrajectory.objects: where the robot handles them)",
    "demo": "the demo's object tracks (the human's)",
}


def _objects_source(eps: list[Episode]) -> str:
    """What ``observation.environment_state`` holds, said once for the dataset."""
    kinds = sorted({ep.objects_source for ep in eps} - {"none"})
    if len(kinds) == 1:
        return OBJECT_SOURCES[kinds[0]]
    return "per episode: " + "; ".join(OBJECT_SOURCES[k] for k in kinds) + " (meta/episodes rwsdk/objects_source)"


def _vec(n: int, names: list[str] | None, unit: str, frame: str | None = None, dtype: str = "float32", **more: Any):
    info = {"unit": unit} | ({"frame": frame} if frame else {}) | more
    return {"dtype": dtype, "shape": [n], "names": names, "info": info}


def features(lay: Layout, ep: Episode, codec: str, fps: float | int, units: list[str]) -> dict[str, dict[str, Any]]:
    """LeRobot feature specs; each non-video feature's ``info`` has its ``unit`` (and ``frame``, ``source``)."""
    names = list(lay.joint_names)
    vel_units = [f"{u}/s" for u in units]
    state_src = "simulated replay (MuJoCo qpos)" if lay.state_source == "replay" else "planned trajectory q"
    feats: dict[str, dict[str, Any]] = {
        "observation.state": _vec(len(names), names, "per joint: see unit_per_name", unit_per_name=units, source=state_src),
        "observation.velocity": _vec(len(names), names, "per joint", unit_per_name=vel_units, source=lay.velocity_source),
        "action": _vec(
            len(names) + 1,
            [*names, "gripper"],
            "per joint; gripper [0 open, 1 closed]",
            unit_per_name=[*units, "1"],
            source="planned trajectory: next frame's q and the gripper command",
        ),
        "observation.ee_pose": _vec(7, POSE, "m; unit quaternion (w, x, y, z)", CANONICAL, source="planned TCP (FK)"),
    }
    if lay.base_pose:
        feats["observation.base_pose"] = _vec(7, POSE, "m; unit quaternion (w, x, y, z)", CANONICAL)
    if lay.objects:
        obj_names = [f"{o}.{c}" for o in lay.objects for c in POSE]
        feats["observation.environment_state"] = _vec(
            7 * len(lay.objects),
            obj_names,
            "m; unit quaternion (w, x, y, z); NaN where not valid",
            CANONICAL,
            source=lay.objects_source,
            objects=list(lay.objects),
        )
        feats["observation.environment_state.valid"] = _vec(len(lay.objects), list(lay.objects), "bool", dtype="bool")
    for side in lay.hand_sides:
        kp = [f"k{i}.{c}" for i in range(KEYPOINTS) for c in "xyz"]
        feats[f"observation.human.{side}_hand.keypoints"] = _vec(
            3 * KEYPOINTS,
            kp,
            "m; NaN where not valid",
            CANONICAL,
            order="MediaPipe / OpenPose 21 (0 wrist)",
            source="the source demo's hand track",
        )
        feats[f"observation.human.{side}_hand.valid"] = _vec(1, None, "bool", dtype="bool")
        if side in lay.mano_widths:
            feats[f"observation.human.{side}_hand.mano_pose"] = _vec(
                lay.mano_widths[side],
                None,
                "MANO pose parameters as the source gave them; NaN where not valid",
                source="the source demo's hand track "
                "(MANO's model is not shipped; shape in meta/episodes rwsdk/<side>_mano_betas)",
            )
    for cam, fr in ep.frames.items():
        h, w = fr.shape[1:3]
        feats[f"observation.images.{cam}"] = {
            "dtype": "video",
            "shape": [h, w, 3],
            "names": ["height", "width", "channels"],
            "info": {
                "video.height": h,
                "video.width": w,
                "video.codec": codec,
                "video.pix_fmt": PIX_FMT,
                "video.is_depth_map": False,
                "video.fps": fps,
                "video.channels": 3,
                "has_audio": False,
            },
        }
        if lay.camera_params:
            k = [f"K{r}{c}" for r in range(3) for c in range(3)]
            feats[f"observation.camera.{cam}.intrinsics"] = _vec(9, k, "px (row-major K)", for_size=[w, h])
            feats[f"observation.camera.{cam}.extrinsics"] = _vec(
                7,
                POSE,
                "m; unit quaternion (w, x, y, z)",
                CANONICAL,
                axes="OpenCV (x right, y down, z forward)",
                meaning="the camera's pose in the frame (camera to world)",
            )
    if lay.replayed:
        feats["next.reward"] = _vec(1, None, "1 on the last frame of a successful replay, else 0")
        feats["next.success"] = _vec(1, None, "bool: the replay succeeded (last frame only)", dtype="bool")
    feats["next.done"] = _vec(1, None, "bool: last frame of the episode", dtype="bool")
    for key in (*INDEX_FEATURES, SOURCE_TIME):
        unit = "s" if key in ("timestamp", SOURCE_TIME) else "1"
        feats[key] = {"dtype": "float32" if unit == "s" else "int64", "shape": [1], "names": None}
    feats["timestamp"]["info"] = {"unit": "s", "meaning": "frame_index / fps: the frame's time in its video"}
    feats[SOURCE_TIME]["info"] = {"unit": "s", "meaning": "the demo time the frame plays, from the demo's first frame"}
    return feats


def episode_columns(ep: Episode, lay: Layout, e: int, start: int, task: int, fps: float | int) -> dict[str, NDArray[Any]]:
    """Every feature's (T, ...) array for episode number ``e`` whose first frame is dataset index ``start``."""
    a = episode_arrays(ep)
    n, t = ep.num_frames, a["timestamps"]
    st = ep.replay_state
    if lay.state_source == "replay":
        q, qd = st["q"], st["qd"]
    else:
        q = a["q"]
        qd = ep.trajectory.qd if lay.velocity_source == "trajectory" else _gradient(q, t)
    cols: dict[str, NDArray[Any]] = {
        "observation.state": q,
        "observation.velocity": qd,
        "action": a["action"],
        "observation.ee_pose": np.concatenate([a["ee_pos"], a["ee_quat"]], axis=1),
    }
    if lay.base_pose:
        cols["observation.base_pose"] = np.repeat(_pose7(np.asarray(ep.trajectory.metadata["base_pose"], float))[None], n, 0)
    if lay.objects:
        have = {o.name: o for o in ep.objects}
        env, valid = np.full((n, 7 * len(lay.objects)), np.nan), np.zeros((n, len(lay.objects)), bool)
        for i, name in enumerate(lay.objects):
            if name in have:
                o = have[name]
                ok = np.isfinite(o.poses).all(axis=(1, 2))
                ok = ok if o.valid is None else ok & np.asarray(o.valid, bool)
                valid[:, i] = ok
                for k in np.flatnonzero(ok):
                    env[k, 7 * i : 7 * i + 7] = _pose7(o.poses[k])
        cols["observation.environment_state"], cols["observation.environment_state.valid"] = env, valid
    for side in lay.hand_sides:
        hands = {h.side: h for h in ep.aligned_demo.hands}
        kp, ok = np.full((n, 3 * KEYPOINTS), np.nan), np.zeros(n, bool)
        if side in hands:
            h = hands[side]
            ok = np.isfinite(h.keypoints).all(axis=(1, 2))
            ok = ok if h.valid is None else ok & np.asarray(h.valid, bool)
            kp[ok] = h.keypoints[ok].reshape(-1, 3 * KEYPOINTS)
        cols[f"observation.human.{side}_hand.keypoints"], cols[f"observation.human.{side}_hand.valid"] = kp, ok
        if side in lay.mano_widths:
            mano = np.full((n, lay.mano_widths[side]), np.nan)
            if side in hands:
                mano[ok] = hands[side].mano_pose[ok]
            cols[f"observation.human.{side}_hand.mano_pose"] = mano
    if lay.camera_params:
        for cam in lay.cameras:
            cols[f"observation.camera.{cam}.intrinsics"] = np.repeat(st[f"camera/{cam}/intrinsics"].reshape(1, 9), n, 0)
            cols[f"observation.camera.{cam}.extrinsics"] = np.stack([_pose7(p) for p in st[f"camera/{cam}/pose"]])
    last = np.arange(n) == n - 1
    if lay.replayed:
        cols["next.reward"] = (last & bool(ep.success)).astype(np.float32)
        cols["next.success"] = last & bool(ep.success)
    cols["next.done"] = last
    cols["timestamp"] = np.arange(n, dtype=np.float64) / fps
    cols[SOURCE_TIME] = a["source_time"] - ep.demo.timestamps[0]
    cols["frame_index"] = np.arange(n, dtype=np.int64)
    cols["episode_index"] = np.full(n, e, dtype=np.int64)
    cols["index"] = np.arange(start, start + n, dtype=np.int64)
    cols["task_index"] = np.full(n, task, dtype=np.int64)
    return cols


def _pose7(T: NDArray[np.float64]) -> NDArray[np.float64]:
    """(7,) position [m] and (w, x, y, z) quaternion of a 4 x 4 pose."""
    return np.concatenate([T[:3, 3], matrix_to_quat_wxyz(T[:3, :3])])


def _gradient(q: NDArray[np.float64], t: NDArray[np.float64]) -> NDArray[np.float64]:
    """dq/dt by central differences (one-sided at the ends), [unit/s]; zeros for a one-frame episode."""
    return np.gradient(q, t, axis=0) if len(t) > 1 else np.zeros_like(q)


def column(pa: Any, x: NDArray[Any], feat: dict[str, Any]) -> Any:
    """A pyarrow column of the feature's dtype: fixed-size lists for vectors, scalars for shape [1]."""
    dtype = {"float32": pa.float32(), "int64": pa.int64(), "bool": pa.bool_()}[feat["dtype"]]
    np_type = {"float32": np.float32, "int64": np.int64, "bool": np.bool_}[feat["dtype"]]
    x = np.asarray(x)
    if feat["shape"] == [1]:
        return pa.array(x.reshape(len(x)).astype(np_type), type=dtype)
    flat = pa.array(x.astype(np_type).ravel(), type=dtype)
    return pa.FixedSizeListArray.from_arrays(flat, x.shape[1])
