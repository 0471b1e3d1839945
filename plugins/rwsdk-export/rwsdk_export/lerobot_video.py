"""MP4 writing of the LeRobot exporter (imageio + imageio-ffmpeg, H.264, yuv420p)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import MissingDependencyError

CODEC = "h264"
PIX_FMT = "yuv420p"


def write_mp4(path: Path, frames: list[NDArray[np.uint8]], fps: float) -> None:
    """Encode the concatenated (T_i, H, W, 3) uint8 frame blocks into one MP4 at ``fps`` [Hz]."""
    try:
        import imageio.v2 as imageio
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        raise MissingDependencyError("imageio-ffmpeg", "video", "rwsdk-export") from None
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = imageio.get_writer(
        str(path), fps=fps, codec="libx264", pixelformat=PIX_FMT, macro_block_size=1, quality=8, ffmpeg_log_level="error"
    )
    try:
        for block in frames:
            for fr in block:
                writer.append_data(fr)
    finally:
        writer.close()
