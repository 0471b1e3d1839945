"""The ``mediapipe_hands`` estimator: a video file -> :class:`rwsdk.HOIDemo` of hand tracks."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from rwsdk.core.demo import HOIDemo
from rwsdk.errors import FileFormatError, ValidationError
from rwsdk_mediapipe.assemble import build_demo
from rwsdk_mediapipe.isolated_env import ensure_environment
from rwsdk_mediapipe.options import WORKER_KEYS, check_depth_matches, check_options
from rwsdk_mediapipe.runner import run_worker


def check_video_path(source: Any) -> Path:
    """The video's path; FileFormatError when it is missing, not a file or empty."""
    if not isinstance(source, (str, Path)):
        raise ValidationError("mediapipe_hands source", "a video file path (str or Path)", type(source).__name__)
    path = Path(source)
    if not path.exists():
        raise FileFormatError(path, "no such file (expected a video)")
    if not path.is_file():
        raise FileFormatError(path, "not a regular file (expected a video)")
    if path.stat().st_size == 0:
        raise FileFormatError(path, "empty file (0 bytes), not a video")
    return path


class MediaPipeHands:
    """``rwsdk.estimators`` plugin ``mediapipe_hands``: RGB(-D) video -> 21-keypoint hand tracks.

    Runs MediaPipe's legacy hand solution (``mediapipe==0.10.21``, CPU, offline) in an isolated
    environment that is built on first use (:func:`rwsdk_mediapipe.ensure_environment`).
    """

    name = "mediapipe_hands"
    inputs = ("video",)

    def estimate(self, source: str | Path, **options: Any) -> HOIDemo:
        """Hand tracks of every frame of the video ``source``.

        Options (all checked before any work):
            max_num_hands (2), model_complexity (0 | 1, default 1), min_detection_confidence (0.5),
            min_tracking_confidence (0.5), static_image_mode (False): MediaPipe's own settings.
            mirrored (False): the footage is mirrored like a selfie preview (see handedness.py).
            hand_scale (1.0): multiplies MediaPipe's metric hand size (the scale assumption).
            intrinsics: (3, 3) K [px] of the video -> metric camera-frame 3D.
            depth: (T, H, W) depth maps aligned with the frames, array or .npy path; with
                depth_scale (1.0) converting its units to metres (0.001 for millimetres).
            T_world_camera: (4, 4) camera-to-world pose for camera-frame output (default: a
                level camera at the world origin).
            fps: frame rate [Hz] overriding the container's; max_frames: stop after N frames.
            progress: True / False / None (auto: a bar from 300 frames on).
            cache_dir, base_python: where and from which interpreter the environment is built.
        """
        path = check_video_path(source)
        o = check_options(options)
        env = ensure_environment(o["cache_dir"], o["base_python"])
        params = {k: o[k] for k in WORKER_KEYS} | {"max_frames": o["max_frames"], "progress_every": 10}
        start = time.perf_counter()
        raw = run_worker(env, path, params, o["progress"])
        seconds = time.perf_counter() - start
        fps = o["fps"] if o["fps"] is not None else raw.fps
        if not (np.isfinite(fps) and fps > 0):
            raise FileFormatError(path, f"the container reports frame rate {raw.fps!r}; pass fps= the video's rate [Hz]")
        if o["depth"] is not None:
            check_depth_matches(o["depth"], raw.num_frames, raw.width, raw.height)
        provenance = {
            "source": str(path),
            "estimator": self.name,
            "license": "the input video's own (unknown to rwsdk)",
            "mediapipe_version": raw.mediapipe_version,
            "environment": str(env.path),
            "environment_pins": list(env.record.get("pins", [])),
            "mediapipe_settings": {k: o[k] for k in WORKER_KEYS},
            "video": {"width": raw.width, "height": raw.height, "fps": raw.fps, "header_frames": raw.header_frames},
            "frames": raw.num_frames,
            "ms_per_frame": round(1e3 * seconds / raw.num_frames, 2),
            "quaternion_order_read": "none: positions only",
            "conversions": [
                f"timestamps i / fps with fps={fps:g} ({'option' if o['fps'] is not None else 'container'})",
                "frames without a detection: valid False, keypoints NaN (never filled in)",
                "confidence = MediaPipe's handedness score of the kept detection",
            ],
        }
        return build_demo(
            raw,
            np.arange(raw.num_frames) / fps,
            mirrored=o["mirrored"],
            hand_scale=o["hand_scale"],
            intrinsics=o["intrinsics"],
            depth=o["depth"],
            T_world_camera=o["T_world_camera"],
            provenance=provenance,
        )


def estimate_video(path: str | Path, out: str | Path | None = None, **options: Any) -> HOIDemo:
    """Video -> :class:`HOIDemo` (options of :meth:`MediaPipeHands.estimate`); saved natively to ``out`` when given."""
    demo = MediaPipeHands().estimate(path, **options)
    if out is not None:
        from rwsdk.io.native import save

        save(demo, out)
    return demo
