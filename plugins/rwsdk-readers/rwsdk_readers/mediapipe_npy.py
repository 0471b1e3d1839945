"""Reader for arrays of 21 MediaPipe hand keypoints per frame (.npy, or .npz with metadata).

Input: ``(T, 21, 3)`` [m] in MediaPipe / OpenPose order, T >= 1, e.g. the dex-retargeting
``right_hand_keypoints.npy`` (wrist-relative, in a MANO-convention wrist frame). A ``.npz`` holds
``keypoints`` and optionally ``timestamps`` (T,) [s], ``side`` ('left' / 'right'), ``valid`` (T,).
The plain array has no timestamps and no handedness: ``fps`` and ``side`` options supply them and
the provenance says they were assumed.

Missing data: a keypoint that is NaN in x, y and z is missing (``keypoint_valid`` False) and its
frame is marked invalid (never filled in); inf, or NaN in only some coordinates, is an error.

Frame: when every present wrist sits at the origin the keypoints are wrist-relative; the demo is
then a ``"world"`` demo whose world *is* that wrist frame, with ``wrist_pose`` = identity on every
frame (such data has no global hand motion, and its z axis is the hand's, not gravity's).
Otherwise the frame is the file's own, unknown one and ``wrist_pose`` is left None.
"""

from __future__ import annotations

import numbers
import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from rwsdk.conventions import MIDDLE_MCP, WRIST
from rwsdk.core.demo import HOIDemo
from rwsdk.core.hand import HandTrack
from rwsdk.errors import FileFormatError, ValidationError
from rwsdk_readers._common import MAX_RATE_HZ, check_clock, check_options, license_beside
from rwsdk_readers._npy_keypoints import (
    NATIVE_HEADER_ENTRY,
    load_keypoint_file,
    looks_like_keypoints,
    missing_keypoints,
    npy_shape,
)

OPTIONS = ("fps", "side", "license")
DEFAULT_FPS = 30.0
WRIST_AT_ORIGIN_TOL_M = 1e-6
HAND_SIZE_RANGE_M = (0.03, 0.3)  # plausible wrist -> middle MCP distance


class MediaPipeKeypointsReader:
    """``rwsdk.readers`` plugin ``mediapipe``: (T, 21, 3) keypoint arrays -> one-hand :class:`HOIDemo`."""

    name = "mediapipe"

    def sniff(self, path: Path) -> bool:
        """A .npy whose header says (T, 21, 3) numbers, or a .npz (not rwsdk native) holding one as ``keypoints``."""
        try:
            path = Path(path)
            if not path.is_file():
                return False
            if path.suffix.lower() == ".npy":
                with path.open("rb") as fh:
                    info = npy_shape(fh)
                return info is not None and looks_like_keypoints(*info)
            if path.suffix.lower() == ".npz":
                with zipfile.ZipFile(path) as z:
                    names = z.namelist()
                    if NATIVE_HEADER_ENTRY in names or "keypoints.npy" not in names:
                        return False
                    with z.open("keypoints.npy") as fh:
                        info = npy_shape(fh)
                return info is not None and looks_like_keypoints(*info)
        except (OSError, zipfile.BadZipFile, ValueError):
            return False
        return False

    def read(self, path: Path, **options: Any) -> HOIDemo:
        """Read keypoints.

        Options:
            fps: frame rate [Hz] of the video the keypoints came from (default 30.0); used only
                when the file has no timestamps (giving both is an error).
            side: ``"left"`` / ``"right"``; default the file's ``side`` or ``"right"``.
            license: licence to record when no LICENSE file sits beside the file.
        """
        check_options(self.name, options, OPTIONS)
        path = Path(path)
        kf = load_keypoint_file(path)
        kp = kf.keypoints
        T = len(kp)
        missing = missing_keypoints(path, kp)
        valid = ~missing.any(axis=1)
        assumptions = ["lengths are metres and keypoints are in MediaPipe order (the file does not say)"]
        if kf.valid is not None:
            valid &= kf.valid
        if kf.timestamps is not None:
            if "fps" in options:
                raise ValidationError(
                    "mediapipe reader option fps", "no fps when the file has timestamps", f"fps={options['fps']!r}"
                )
            t = kf.timestamps
            timing = "timestamps from the file; " + check_clock(path, t, hint="resample onto one regular clock first")
        else:
            fps = options.get("fps", DEFAULT_FPS)
            if isinstance(fps, bool) or not (isinstance(fps, numbers.Real) and np.isfinite(fps) and 0 < fps <= MAX_RATE_HZ):
                raise ValidationError("mediapipe reader option fps", f"a frame rate in (0, {MAX_RATE_HZ:g}] [Hz]", repr(fps))
            t = np.arange(T) / float(fps)
            timing = f"timestamps i / fps with fps={float(fps):g} ({'option' if 'fps' in options else 'default'})"
            assumptions.append(
                f"fps={float(fps):g}: the file has no timestamps; frames assumed evenly spaced at the source video's rate"
            )
        side = options.get("side")
        if side is not None and kf.side is not None and side != kf.side:
            raise FileFormatError(path, f"the file says side {kf.side!r}, the side option says {side!r}")
        if side is None and kf.side is None:
            assumptions.append("side='right': the file has no handedness (default)")
        elif kf.side is None:
            assumptions.append(f"side={side!r}: the file has no handedness (option)")
        side = side or kf.side or "right"

        present_wrist = valid & ~missing[:, WRIST]
        wrist_relative = bool(np.all(np.abs(kp[present_wrist, WRIST]) <= WRIST_AT_ORIGIN_TOL_M))
        if wrist_relative:
            wrist_pose = np.broadcast_to(np.eye(4), (T, 4, 4))
            frame_read = (
                "wrist-relative keypoints (wrist at the origin on every valid frame), "
                "in the file's wrist frame (MANO convention for dex-retargeting data)"
            )
            demo_frame = (
                "'world' is the wrist frame itself: wrist_pose = identity on every frame, "
                "no global hand motion; its z is the hand's axis, not gravity-up"
            )
        else:
            wrist_pose = None
            worst = float(np.abs(kp[present_wrist, WRIST]).max())
            frame_read = f"the file's own frame (not wrist-relative: wrist up to {worst:.3g} m from the origin); frame unknown"
            demo_frame = "'world' is the file's unknown frame; wrist_pose unknown (None)"
            warnings.warn(
                f"{path}: keypoints are not wrist-relative; the demo frame is the file's unknown frame", UserWarning, stacklevel=2
            )
        if valid.any():  # valid frames have all 21 keypoints
            size = float(np.median(np.linalg.norm(kp[valid, MIDDLE_MCP] - kp[valid, WRIST], axis=-1)))
            lo, hi = HAND_SIZE_RANGE_M
            if not lo <= size <= hi:
                warnings.warn(
                    f"{path}: median wrist-middle MCP distance {size:.4g} is not a hand's in metres ({lo}-{hi} m)",
                    UserWarning,
                    stacklevel=2,
                )

        hand = HandTrack(side=side, timestamps=t, keypoints=kp, valid=valid, keypoint_valid=~missing, wrist_pose=wrist_pose)
        provenance = {
            "dataset": f"MediaPipe hand keypoints ({path.name})",
            "license": license_beside(path, options.get("license")),
            "quaternion_order_read": "none: the file holds keypoint positions only",
            "frame_read": frame_read,
            "demo_frame": demo_frame,
            "conversions": [
                "none to the values: metres and MediaPipe order kept"
                + ("" if kf.keypoints.dtype == np.float64 else ", cast to float64"),
                timing,
                "keypoints NaN in x, y, z -> keypoint_valid False, their frames valid False",
            ]
            + (["wrist_pose = identity (the keypoints are wrist-relative)"] if wrist_relative else []),
            "assumptions": assumptions,
            "frames": T,
            "valid_frames": int(valid.sum()),
        }
        return HOIDemo(timestamps=t, hands=(hand,), frame="world", provenance=provenance)

    def describe(self) -> dict[str, str]:
        return {
            "format": ".npy (T, 21, 3) [m] MediaPipe order, or .npz with keypoints + optional timestamps, side, valid",
            "quaternion_order": "none read (positions only)",
            "frame": "wrist-relative keypoints -> 'world' demo whose world is the wrist frame, wrist_pose = identity",
            "conversions": "none to values; timestamps from fps (default 30) when absent; "
            "NaN rows -> missing keypoints, invalid frames",
            "options": "fps=30.0, side='right' (when the file has none), license=None",
        }
