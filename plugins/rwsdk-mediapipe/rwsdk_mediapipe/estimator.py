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
from rwsdk_mediapipe.runner import RawDetections, run_worker_batch

SAMPLE_CLIP = Path(__file__).resolve().parents[1] / "tests" / "data" / "hand_video" / "right_hand_clip.mp4"
"""The real clip of the source tree (81 frames of a right hand, see its PROVENANCE.md); not in the wheel."""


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
    capabilities = frozenset({"batch", "sample_input"})  # estimate(video), estimate_batch(videos)
    inputs = ("video",)

    @property
    def conformance(self) -> dict[str, Any]:
        """Conformance declaration: video samples (the source tree's clip when present) and, when the isolated
        environment is not built, why the input checks cannot run here (they never build it)."""
        from rwsdk.errors import EstimatorEnvironmentError
        from rwsdk_mediapipe.isolated_env import find_environment

        try:
            ready = find_environment() is not None
            why = "" if ready else "the isolated MediaPipe environment is not built (ensure_environment() builds it, from PyPI)"
        except EstimatorEnvironmentError as exc:  # no mediapipe wheels for this interpreter
            why = f"the isolated MediaPipe environment cannot be made here: {exc}"
        samples = [SAMPLE_CLIP] if SAMPLE_CLIP.is_file() else []
        decl: dict[str, Any] = {"samples": samples}
        if why:
            decl["unavailable"] = why
        return decl

    def estimate(self, source: str | Path, **options: Any) -> HOIDemo:
        """Hand tracks of every frame of the video ``source`` (:meth:`estimate_batch` of one video).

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
        return self.estimate_batch([source], **options)[0]

    def estimate_batch(self, sources: list[str | Path], **options: Any) -> list[HOIDemo]:
        """One HOIDemo per video of ``sources``, from one worker process (MediaPipe starts once; every video gets a
        fresh tracker, so each result equals :meth:`estimate` of that video alone). Options as :meth:`estimate`;
        ``depth`` only with a single video (the maps belong to one video).

        Raises:
            ValidationError: an option is invalid, or depth is given for several videos.
            FileFormatError: a source is not a readable video (naming it).
        """
        paths = [check_video_path(s) for s in sources]
        o = check_options(options)
        if o["depth"] is not None and len(paths) != 1:
            raise ValidationError(
                "mediapipe_hands option depth", "one video (depth maps belong to one video)", f"{len(paths)} videos"
            )
        if not paths:
            return []
        env = ensure_environment(o["cache_dir"], o["base_python"])
        params = {k: o[k] for k in WORKER_KEYS} | {"max_frames": o["max_frames"], "progress_every": 10}
        start = time.perf_counter()
        raws = run_worker_batch(env, paths, params, o["progress"])
        seconds = time.perf_counter() - start
        frames = sum(r.num_frames for r in raws)
        return [self._demo(path, raw, o, env, seconds / frames) for path, raw in zip(paths, raws, strict=True)]

    def _demo(self, path: Path, raw: RawDetections, o: dict[str, Any], env: Any, s_per_frame: float) -> HOIDemo:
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
            "ms_per_frame": round(1e3 * s_per_frame, 2),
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
