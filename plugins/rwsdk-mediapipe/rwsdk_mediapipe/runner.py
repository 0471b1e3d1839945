"""Run the MediaPipe worker in the isolated environment and collect its raw detections.

The parent (this module, in rwsdk's environment) starts ``<env python> -I _worker.py VIDEO OUT.npz
PARAMS [VIDEO OUT.npz]...`` with a clean environment (no PYTHONPATH / PYTHONHOME, so nothing from rwsdk's numpy 2
stack leaks in), reads the worker's JSON-lines events from stdout to drive a tqdm progress bar,
keeps stderr (MediaPipe's own logging) in a temporary file for error messages, and loads the
``.npz`` handoff file the worker wrote (see ``_worker.py`` for the protocol).
"""

from __future__ import annotations

import json
import os
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import EstimatorRunError, FileFormatError
from rwsdk_mediapipe.isolated_env import IsolatedEnvironment

WORKER = Path(__file__).with_name("_worker.py")
PROGRESS_MIN_FRAMES = 300
"""With ``progress=None`` the bar is shown for videos of at least this many frames."""
_ERROR_CODES = {"not_a_video": "not a readable video", "no_frames": "a video with zero decodable frames"}


@dataclass(frozen=True, eq=False)
class RawDetections:
    """What the worker found, per frame and hand slot (M = max_num_hands).

    Attributes:
        image_landmarks: (T, M, 21, 3) normalised x, y [image width / height], MediaPipe's relative z.
        world_landmarks: (T, M, 21, 3) [m], hand-centred, axes parallel to the camera's.
        label: (T, M) int8, 0 = MediaPipe "Left", 1 = "Right", -1 = empty slot.
        score: (T, M) handedness score in [0, 1], NaN for empty slots.
        pos_msec: (T,) decoder timestamps [ms].
        fps, width, height, header_frames, mediapipe_version: from the video and the worker.
    """

    image_landmarks: NDArray[np.float64]
    world_landmarks: NDArray[np.float64]
    label: NDArray[np.int8]
    score: NDArray[np.float64]
    pos_msec: NDArray[np.float64]
    fps: float
    width: int
    height: int
    header_frames: int
    mediapipe_version: str

    @property
    def num_frames(self) -> int:
        return len(self.pos_msec)


def _tail(path: Path, n: int = 15) -> str:
    try:
        lines = [ln for ln in path.read_text(errors="replace").splitlines() if ln.strip()]
    except OSError:
        return ""
    return "\n".join(lines[-n:])


def run_worker(env: IsolatedEnvironment, video: Path, params: dict[str, Any], progress: bool | None = None) -> RawDetections:
    """Detect hands on every frame of ``video`` in the isolated environment (see :func:`run_worker_batch`)."""
    return run_worker_batch(env, [video], params, progress)[0]


def run_worker_batch(
    env: IsolatedEnvironment, videos: list[Path], params: dict[str, Any], progress: bool | None = None
) -> list[RawDetections]:
    """Detect hands on every frame of each of ``videos``, in order, in one worker process (MediaPipe loads once;
    each video gets a fresh ``Hands`` instance).

    Raises:
        FileFormatError: the worker cannot open a file as a video, or it has no frames (naming that file).
        EstimatorRunError: the worker crashed (the message carries its last stderr lines).
    """
    from tqdm.auto import tqdm

    if not videos:
        return []
    clean_env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    clean_env["GLOG_minloglevel"] = "2"
    with tempfile.TemporaryDirectory(prefix="rwsdk-mediapipe-") as tmp:
        outs, err_path = [Path(tmp) / f"detections_{i}.npz" for i in range(len(videos))], Path(tmp) / "stderr.txt"
        cmd = [str(env.python), "-I", str(WORKER), str(videos[0]), str(outs[0]), json.dumps(params)]
        for v, o in zip(videos[1:], outs[1:], strict=True):
            cmd += [str(v), str(o)]
        error: dict | None = None
        bar, current = None, 0
        with (
            open(err_path, "w") as err,
            subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=err, stdin=subprocess.DEVNULL, text=True, env=clean_env) as proc,
        ):
            for line in proc.stdout or ():
                try:
                    ev = json.loads(line)
                except ValueError:
                    continue  # a native library printing to stdout; not part of the protocol
                kind = ev.get("event")
                if kind == "start":
                    current = int(ev.get("index", 0))
                elif kind == "opened":
                    total = int(ev.get("frames") or 0)
                    show = total >= PROGRESS_MIN_FRAMES if progress is None else progress
                    if bar is not None:
                        bar.close()
                    bar = tqdm(total=total or None, unit="frame", desc=f"mediapipe {videos[current].name}", disable=not show)
                elif kind == "progress" and bar is not None:
                    bar.update(int(ev["done"]) - bar.n)
                elif kind == "finished" and bar is not None:
                    bar.update(int(ev["frames"]) - bar.n)
                elif kind == "error":
                    error = ev
            rc = proc.wait()
        if bar is not None:
            bar.close()
        if error is not None:
            what = _ERROR_CODES.get(error.get("code"), "unreadable")
            raise FileFormatError(videos[current], f"{what}: {error.get('detail')}")
        missing = [v for v, o in zip(videos, outs, strict=True) if not o.is_file()]
        if rc != 0 or missing:
            where = missing[0] if missing else videos[current]
            raise EstimatorRunError("mediapipe_hands", f"the worker exited with status {rc} on {where}", _tail(err_path))
        return [_load(o) for o in outs]


def _load(out: Path) -> RawDetections:
    with np.load(out, allow_pickle=False) as z:
        return RawDetections(
            image_landmarks=z["image_landmarks"].astype(np.float64),
            world_landmarks=z["world_landmarks"].astype(np.float64),
            label=z["label"],
            score=z["score"].astype(np.float64),
            pos_msec=z["pos_msec"].astype(np.float64),
            fps=float(z["fps"]),
            width=int(z["width"]),
            height=int(z["height"]),
            header_frames=int(z["header_frames"]),
            mediapipe_version=str(z["mediapipe_version"]),
        )
