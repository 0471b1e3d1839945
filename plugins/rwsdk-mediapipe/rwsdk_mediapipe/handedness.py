"""MediaPipe's handedness labels -> rwsdk sides, and one detection per side and frame.

MediaPipe's hand solution labels handedness *assuming the image is mirrored* (a selfie camera
whose preview is flipped). On ordinary, unmirrored footage its "Left" is the person's right hand:
checked on the dex-retargeting right-hand video, where every frame's hand is labelled "Left"
(score ~0.96). So with ``mirrored=False`` (the default) "Left" -> ``"right"`` and "Right" ->
``"left"``; with ``mirrored=True`` (footage that was flipped like a selfie preview) the labels are
kept.

When two detections in one frame map to the same side (MediaPipe sometimes doubles a hand), the
one with the higher handedness score is kept and the frame is counted in the provenance.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

LEFT_LABEL, RIGHT_LABEL = 0, 1


def side_codes(label: NDArray[np.int8], mirrored: bool) -> NDArray[np.int8]:
    """(T, M) MediaPipe labels -> (T, M) side codes: 0 = left, 1 = right, -1 = empty."""
    label = np.asarray(label)
    if mirrored:
        return label.copy()
    return np.where(label == LEFT_LABEL, 1, np.where(label == RIGHT_LABEL, 0, -1)).astype(np.int8)


def pick_side(codes: NDArray[np.int8], score: NDArray[np.float64], side_code: int) -> tuple[NDArray[np.int64], int]:
    """Slot index (T,) of the best detection of ``side_code`` per frame (-1 where none) and the
    number of frames where more than one detection claimed that side."""
    mine = codes == side_code
    masked = np.where(mine, np.nan_to_num(score, nan=0.0), -1.0)
    best = np.argmax(masked, axis=1)
    best = np.where(mine.any(axis=1), best, -1)
    return best, int((mine.sum(axis=1) > 1).sum())
