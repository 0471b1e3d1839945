"""A demo played at other times: every track of an :class:`HOIDemo` resampled at given source times.

A retimed robot trajectory (:mod:`rwsdk.embodiments.arm.retime`) has more frames than its demo and records in
``metadata["source_time"]`` the demo time each of its frames plays; :func:`resample_demo` gives the demo on those
frames, so demo-side arrays (object poses, hand keypoints) line up with the trajectory frame by frame.

Between the two source frames around a sample, positions interpolate linearly and rotations by slerp
(``scipy.spatial.transform.Slerp``); a sample is valid when both frames around it are, or when it falls on a
valid frame. Invalid samples hold NaN, as missing source frames do.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rwsdk.core.body import BodyTrack
from rwsdk.core.demo import Camera, HOIDemo, Segment
from rwsdk.core.hand import HandTrack
from rwsdk.core.object import ObjectTrack
from rwsdk.core.validation import as_array, check_timestamps, frozen
from rwsdk.errors import ValidationError

ON_FRAME_TOL = 1e-9  # [s] a sample this close to a source frame plays that frame


def check_source_time(field: str, source_time: ArrayLike, n: int, t: NDArray[np.float64]) -> NDArray[np.float64]:
    """``source_time`` as a read-only (n,) float64 array of finite, non-decreasing times inside ``[t[0], t[-1]]`` [s].

    A tolerance of 1e-6 of the span (at least 1e-6 s) is allowed at the ends, as the simulator's
    ``source_frames``; the result is clipped into the span.

    Raises:
        ValidationError: naming ``field``, with what arrived (shape, first bad sample, or the range).
    """
    try:
        s = np.asarray(source_time, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValidationError(field, f"({n},) demo times [s]", f"{type(source_time).__name__} ({exc})") from None
    if s.shape != (n,):
        raise ValidationError(field, f"({n},) demo times [s], one per trajectory frame", f"shape {s.shape}")
    bad = ~np.isfinite(s)
    if bad.any():
        raise ValidationError(field, "finite demo times [s]", repr(s[bad][0]), int(np.flatnonzero(bad)[0]))
    if n > 1 and (np.diff(s) < 0).any():
        i = int(np.flatnonzero(np.diff(s) < 0)[0]) + 1
        raise ValidationError(field, "non-decreasing demo times [s]", f"{s[i - 1]!r} then {s[i]!r}", i)
    eps = 1e-6 * max(1.0, float(t[-1] - t[0]))
    if n and (s[0] < t[0] - eps or s[-1] > t[-1] + eps):
        raise ValidationError(field, f"times inside the demo's clock [{t[0]:.6g}, {t[-1]:.6g}] s", f"[{s[0]:.6g}, {s[-1]:.6g}] s")
    return frozen(np.clip(s, t[0], t[-1]))


def bracket(t: NDArray[np.float64], s: NDArray[np.float64]) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]:
    """Source frames around each sample and the blend weight: ``(lo, hi, w)``, each (M,).

    Sample j lies between frames ``lo[j]`` and ``hi[j] = lo[j] + 1`` (``hi == lo`` on the last frame) at
    fraction ``w[j]`` in [0, 1); ``w`` is exactly 0 on a source frame (within :data:`ON_FRAME_TOL`).
    """
    lo = np.clip(np.searchsorted(t, s + ON_FRAME_TOL, side="right") - 1, 0, len(t) - 1)
    hi = np.minimum(lo + 1, len(t) - 1)
    span = t[hi] - t[lo]
    w = np.where(span > 0, (s - t[lo]) / np.where(span > 0, span, 1.0), 0.0)
    w = np.where(np.abs(s - t[lo]) <= ON_FRAME_TOL, 0.0, np.clip(w, 0.0, 1.0))
    return lo, hi, w


def _valid_at(valid: NDArray[np.bool_], lo: NDArray[np.intp], hi: NDArray[np.intp], w: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(M, ...) a sample is valid when both frames around it are, or it falls on a valid one."""
    on = (w == 0).reshape((-1,) + (1,) * (valid.ndim - 1))
    return valid[lo] & (valid[hi] | on)


def resample_points(
    t: NDArray[np.float64], x: NDArray[np.float64], valid: NDArray[np.bool_], s: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:  # fmt: skip
    """Linear interpolation of ``x`` (T, ...) at source times ``s`` (M,); ``valid`` (T,) or (T, ...) like x's leading dims.

    Returns:
        (x at s (M, ...), valid (M, ...) shaped like ``valid``); invalid samples hold NaN.
    """
    lo, hi, w = bracket(t, s)
    ok = _valid_at(valid, lo, hi, w)
    src = np.where(valid.reshape(valid.shape + (1,) * (x.ndim - valid.ndim)), x, 0.0)
    wb = w.reshape((-1,) + (1,) * (x.ndim - 1))
    out = (1.0 - wb) * src[lo] + wb * src[hi]
    out[~np.broadcast_to(ok.reshape(ok.shape + (1,) * (x.ndim - ok.ndim)), out.shape)] = np.nan
    return out, ok


def resample_poses(
    t: NDArray[np.float64], poses: NDArray[np.float64], valid: NDArray[np.bool_], s: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:  # fmt: skip
    """(T, 4, 4) poses at source times ``s`` (M,): positions linear, rotations slerp; returns (poses (M, 4, 4), valid (M,)).

    Invalid samples are NaN. Slerp runs over the valid source frames, so between two valid neighbours it is the
    slerp of that pair, as :func:`rwsdk.embodiments.arm.retime.resample_grasp` does for the grasp.
    """
    from scipy.spatial.transform import Rotation, Slerp

    pos, ok = resample_points(t, poses[:, :3, 3], valid, s)
    out = np.full((len(s), 4, 4), np.nan)
    idx = np.flatnonzero(valid)
    if ok.any():
        if idx.size > 1:
            rot = Slerp(t[idx], Rotation.from_matrix(poses[idx, :3, :3]))(np.clip(s[ok], t[idx[0]], t[idx[-1]]))
            out[ok, :3, :3] = rot.as_matrix()
        else:  # one valid frame: only samples on it are valid
            out[ok, :3, :3] = poses[idx[0], :3, :3]
        out[ok, :3, 3] = pos[ok]
        out[ok, 3] = (0.0, 0.0, 0.0, 1.0)
    return out, ok


def remap_segments(segments: tuple[Segment, ...], t: NDArray[np.float64], s: NDArray[np.float64]) -> tuple[Segment, ...]:
    """Segments ``[start, end)`` of source frames (times ``t``) as segments of the samples at source times ``s``."""
    out = []
    for seg in segments:
        start = int(np.searchsorted(s, t[seg.start] - ON_FRAME_TOL))
        end = len(s) if seg.end >= len(t) else int(np.searchsorted(s, t[seg.end] - ON_FRAME_TOL))
        if end > start:
            out.append(Segment(seg.label, start, end, seg.hand, seg.object))
    return tuple(out)


def resample_demo(demo: HOIDemo, source_time: ArrayLike, timestamps: ArrayLike) -> HOIDemo:
    """``demo`` played at ``source_time`` (M,) [s, the demo's clock], stamped ``timestamps`` (M,) [s].

    Hands (keypoints per keypoint, wrist pose, confidence), objects (poses), the body (joint positions, root
    pose) and a per-frame camera pose are interpolated (positions linear, rotations slerp); MANO pose
    parameters take the nearer source frame; segments map to the samples whose source time lies in them. The
    result records ``provenance["resampled"]`` (source frame count and the sample count).

    Raises:
        ValidationError: ``source_time`` not (M,) finite, non-decreasing and inside the demo's clock, or
            ``timestamps`` not (M,) strictly increasing.
    """
    t = demo.timestamps
    new_t = as_array("resample_demo.timestamps", timestamps, (None,))
    check_timestamps("resample_demo.timestamps", new_t)
    if len(new_t) == 0:
        raise ValidationError("resample_demo.timestamps", "at least one frame", "0 frames")
    s = check_source_time("resample_demo.source_time", source_time, len(new_t), t)
    lo, hi, w = bracket(t, s)
    near = np.where(w <= 0.5, lo, hi)
    hands = tuple(_hand(h, s, new_t, near) for h in demo.hands)
    objects = tuple(_object(o, s, new_t) for o in demo.objects)
    body = None if demo.body is None else _body(demo.body, s, new_t)
    camera = demo.camera
    if camera is not None and camera.T_world_camera is not None and camera.T_world_camera.ndim == 3:
        cam_poses, _ = resample_poses(t, camera.T_world_camera, np.ones(len(t), bool), s)
        camera = Camera(camera.intrinsics, cam_poses, camera.width, camera.height)
    provenance: dict[str, Any] = {**demo.provenance, "resampled": {"source_frames": demo.num_frames, "frames": len(s)}}
    return demo.replace(
        timestamps=new_t, hands=hands, objects=objects, body=body, camera=camera,
        segments=remap_segments(demo.segments, t, s), provenance=provenance,
    )  # fmt: skip


def _hand(h: HandTrack, s: NDArray[np.float64], new_t: NDArray[np.float64], near: NDArray[np.intp]) -> HandTrack:
    t = h.timestamps
    valid = np.asarray(h.valid, bool)
    present = valid[:, None] & np.asarray(h.keypoint_valid, bool)
    kp, kv = resample_points(t, h.keypoints, present, s)
    conf, ok = resample_points(t, np.asarray(h.confidence, float), valid, s)
    wrist = None if h.wrist_pose is None else resample_poses(t, h.wrist_pose, valid, s)[0]
    return HandTrack(
        side=h.side, timestamps=new_t, keypoints=kp, valid=ok, confidence=np.where(ok, conf, 0.0), keypoint_valid=kv,
        wrist_pose=wrist, mano_pose=None if h.mano_pose is None else h.mano_pose[near], mano_betas=h.mano_betas,
    )  # fmt: skip


def _object(o: ObjectTrack, s: NDArray[np.float64], new_t: NDArray[np.float64]) -> ObjectTrack:
    poses, ok = resample_poses(o.timestamps, o.poses, np.asarray(o.valid, bool), s)
    return ObjectTrack(
        name=o.name, timestamps=new_t, poses=poses, valid=ok, mesh=o.mesh, scale=o.scale, tags=o.tags, uid=o.uid
    )  # fmt: skip


def _body(b: BodyTrack, s: NDArray[np.float64], new_t: NDArray[np.float64]) -> BodyTrack:
    valid = np.asarray(b.valid, bool)
    pos, ok = resample_points(b.timestamps, b.positions, valid, s)
    root = None if b.root_pose is None else resample_poses(b.timestamps, b.root_pose, valid, s)[0]
    return BodyTrack(
        joint_names=b.joint_names, timestamps=new_t, positions=pos, parents=b.parents, root_pose=root, valid=ok,
        skeleton=b.skeleton,
    )  # fmt: skip
