"""MP4 writing of the LeRobot exporter: the ffmpeg that imageio-ffmpeg bundles, yuv420p, H.264 or AV1.

Each episode is encoded to its own segment first (its size on disk decides the file rollover, as in LeRobot's
writer); the segments of one file are then joined by stream copy (ffmpeg concat demuxer, no re-encoding), so
frame ``k`` of the ``j``-th episode of a file sits at ``sum(T_i for i < j) / fps + k / fps`` [s].
"""

from __future__ import annotations

import functools
import os
import subprocess
import tempfile
from fractions import Fraction
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import FileFormatError, MissingDependencyError, ValidationError

PIX_FMT = "yuv420p"
# codec name recorded in info.json -> (ffmpeg encoder, encoder options)
CODECS: dict[str, tuple[str, tuple[str, ...]]] = {
    # no B-frames: with them each segment starts with a decode delay (negative dts, an edit list) that the stream
    # copy join does not carry over, and frames after a join decode 0.65 ms early, past LeRobot's 1e-4 s tolerance
    "h264": ("libx264", ("-crf", "10", "-bf", "0")),
    # LeRobot's VideoEncoderConfig defaults for libsvtav1: crf 30, preset 12, GOP 2 (fast random access)
    "av1": ("libsvtav1", ("-crf", "30", "-preset", "12", "-g", "2")),
}
_TAIL = 2000  # characters of ffmpeg's stderr quoted in an error


def ffmpeg_exe() -> str:
    """Path of the ffmpeg executable bundled with imageio-ffmpeg."""
    try:
        import imageio_ffmpeg
    except ImportError:
        raise MissingDependencyError("imageio-ffmpeg", "video", "rwsdk-export") from None
    return str(imageio_ffmpeg.get_ffmpeg_exe())


@functools.lru_cache(maxsize=4)
def _encoders(exe: str) -> frozenset[str]:
    out = subprocess.run([exe, "-hide_banner", "-encoders"], capture_output=True, text=True, check=True).stdout
    return frozenset(line.split()[1] for line in out.splitlines() if len(line.split()) > 1 and line.startswith(" V"))


def check_codec(codec: str, who: str, encode: bool) -> None:
    """ValidationError unless ``codec`` is a key of :data:`CODECS` (and, with ``encode``, the bundled ffmpeg has
    its encoder)."""
    if codec not in CODECS:
        raise ValidationError(f"{who}.video_codec", f"one of {sorted(CODECS)}", repr(codec))
    if not encode:
        return
    exe = ffmpeg_exe()
    if CODECS[codec][0] not in _encoders(exe):
        raise ValidationError(f"{who}.video_codec", f"a codec whose encoder {exe} has", f"{codec} ({CODECS[codec][0]})")


def _run(cmd: list[str], path: Path, stdin_frames: NDArray[np.uint8] | None = None) -> None:
    """Run ffmpeg (SVT-AV1's banner silenced), feeding raw frames on stdin; FileFormatError with its stderr."""
    env = {**os.environ, "SVT_LOG": "1"}  # SVT-AV1 logs errors only
    with tempfile.TemporaryFile() as err:
        p = subprocess.Popen(cmd, stdin=subprocess.PIPE if stdin_frames is not None else None, stderr=err, env=env)
        try:
            if stdin_frames is not None and p.stdin is not None:
                for fr in stdin_frames:
                    p.stdin.write(np.ascontiguousarray(fr).tobytes())
                p.stdin.close()
        except BrokenPipeError:
            pass
        rc = p.wait()
        if rc != 0:
            err.seek(0)
            tail = err.read().decode(errors="replace")[-_TAIL:]
            raise FileFormatError(path, f"ffmpeg exited with {rc}: {tail.strip()}")


def encode_segment(path: Path, frames: NDArray[np.uint8], fps: float, codec: str) -> None:
    """Encode (T, H, W, 3) uint8 RGB frames (H, W even) into one MP4 at ``fps`` [Hz] with ``codec``."""
    encoder, opts = CODECS[codec]
    h, w = frames.shape[1:3]
    rate = str(Fraction(fps).limit_denominator())
    path.parent.mkdir(parents=True, exist_ok=True)
    cmd = [ffmpeg_exe(), "-y", "-v", "error", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}", "-r", rate]
    cmd += ["-i", "-", "-an", "-c:v", encoder, *opts, "-pix_fmt", PIX_FMT, str(path)]
    _run(cmd, path, frames)


def join_segments(parts: list[Path], out: Path) -> None:
    """Concatenate MP4 segments of one codec / size / rate into ``out`` by stream copy (no re-encoding)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    listing = out.with_name(out.name + ".concat.txt")
    quoted = [p.resolve().as_posix().replace("'", "'\\''") for p in parts]  # the demuxer's quoting
    listing.write_text("".join(f"file '{q}'\n" for q in quoted))
    try:
        cmd = [ffmpeg_exe(), "-y", "-v", "error", "-f", "concat", "-safe", "0", "-i", str(listing), "-c", "copy"]
        _run([*cmd, str(out)], out)
    finally:
        listing.unlink()
