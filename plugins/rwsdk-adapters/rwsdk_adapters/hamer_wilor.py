"""Reader for HaMeR / WiLoR hand predictions dumped from their demo loop (``.npz``).

Neither demo writes keypoints in a fixed format (they render images and export meshes), so this
reader defines the smallest layout that keeps what the models return, under the names their
``demo.py`` uses. One row per detected hand crop, N rows:

- ``frame`` (N,) int >= 0: the video frame of the crop;
- ``is_right`` (N,) 0 / 1: the crop's side (``batch["right"]``);
- ``pred_keypoints_3d`` (N, 21, 3) [m]: ``out["pred_keypoints_3d"]``, OpenPose / MediaPipe order,
  relative to the camera translation;
- ``pred_cam_t_full`` (N, 3) [m]: the full-image camera translation (``cam_crop_to_full``), OpenCV
  camera frame (x right, y down, z forward);
- ``left_flipped_back`` () bool: True when the x of left-hand keypoints was already negated (as
  WiLoR's demo does with ``joints[:, 0] = (2 * is_right - 1) * joints[:, 0]``), False when they are
  the raw model output in the mirrored crop (HaMeR's demo flips only the vertices);
- optional ``score`` (N,): detector confidence; ``focal_length`` () [px] (the demo's
  ``scaled_focal_length``) and ``img_size`` (2,) [px, (width, height)] for the intrinsics
  (principal point at the image centre, as ``cam_crop_to_full`` assumes).

Output: frame ``"camera"``, one :class:`HandTrack` per side present, T = max(frame) + 1 frames at
``fps``; frames without a crop of that side are invalid (NaN). Two crops of one side in a frame:
the higher score (or the first) is kept and counted in the provenance.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from rwsdk.core.clock import check_clock
from rwsdk.core.demo import Camera, HOIDemo
from rwsdk.core.hand import HandTrack
from rwsdk.errors import FileFormatError
from rwsdk.io.input_files import check_array_file
from rwsdk_adapters._common import check_fps, check_options

OPTIONS = ("fps", "license")
REQUIRED = ("frame", "is_right", "pred_keypoints_3d", "pred_cam_t_full", "left_flipped_back")


def _arrays(path: Path) -> dict[str, np.ndarray]:
    check_array_file(path)  # every member's claimed size within the limit, before numpy allocates
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: np.asarray(z[k]) for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, AttributeError) as exc:
        raise FileFormatError(path, f"cannot read as .npz without pickles: {exc}") from None
    missing = [k for k in REQUIRED if k not in data]
    if missing:
        raise FileFormatError(path, f"missing arrays {missing} (found {sorted(data)})")
    return data


def _check(path: Path, name: str, a: np.ndarray, shape: tuple, kinds: str) -> np.ndarray:
    ok = a.ndim == len(shape) and all(s is None or s == d for s, d in zip(shape, a.shape)) and a.dtype.kind in kinds
    if not ok:
        raise FileFormatError(path, f"{name}: expected shape {shape} of kind {kinds!r}, got {a.shape} {a.dtype}")
    return a


class HamerWilorReader:
    """``rwsdk.readers`` plugin ``hamer_wilor``: HaMeR / WiLoR keypoint dumps -> camera-frame hand tracks."""

    name = "hamer_wilor"
    conformance: ClassVar[dict[str, Any]] = {
        "samples": [{"path": "samples/wilor_hands.npz", "frames": 6, "valid_frames": {"hand:left": 3, "hand:right": 5}}]
    }

    def sniff(self, path: Path) -> bool:
        path = Path(path)
        if not path.is_file() or path.suffix.lower() != ".npz":
            return False
        try:
            with zipfile.ZipFile(path) as z:
                names = set(z.namelist())
        except (OSError, zipfile.BadZipFile):
            return False
        return "__rwsdk__.npy" not in names and {"pred_keypoints_3d.npy", "pred_cam_t_full.npy"} <= names

    def read(self, path: Path, **options: Any) -> HOIDemo:
        """Options: fps (30.0), license."""
        check_options(self.name, options, OPTIONS)
        fps = check_fps(self.name, options.get("fps", 30.0))
        path = Path(path)
        d = _arrays(path)
        frame = _check(path, "frame", d["frame"], (None,), "iu")
        n = len(frame)
        right = _check(path, "is_right", d["is_right"], (n,), "biuf")
        kp = _check(path, "pred_keypoints_3d", d["pred_keypoints_3d"], (n, 21, 3), "f").astype(float)
        cam_t = _check(path, "pred_cam_t_full", d["pred_cam_t_full"], (n, 3), "f").astype(float)
        flipped = bool(_check(path, "left_flipped_back", d["left_flipped_back"], (), "b"))
        score = _check(path, "score", d["score"], (n,), "f").astype(float) if "score" in d else np.ones(n)
        if n == 0 or frame.min() < 0:
            raise FileFormatError(path, "frame: expected at least one row and frame numbers >= 0")
        if not set(np.unique(right).tolist()) <= {0, 1}:
            raise FileFormatError(path, f"is_right: expected 0 / 1, got values {np.unique(right).tolist()}")
        bad = np.flatnonzero(~(np.isfinite(kp).all(axis=(1, 2)) & np.isfinite(cam_t).all(axis=1)))
        if bad.size:
            raise FileFormatError(path, f"row {int(bad[0])}: non-finite keypoints or camera translation")
        if not flipped:
            kp[right == 0, :, 0] *= -1.0  # back from the mirrored crop the model saw
        pts = kp + cam_t[:, None, :]
        T = int(frame.max()) + 1
        t = np.arange(T) / fps
        hands, doubled = [], {}
        for side, code in (("left", 0), ("right", 1)):
            rows = np.flatnonzero(right == code)
            if not rows.size:
                continue
            out, conf, taken = np.full((T, 21, 3), np.nan), np.zeros(T), np.full(T, -np.inf)
            dup = 0
            for r in rows[np.argsort(-score[rows], kind="stable")]:
                f = int(frame[r])
                if np.isfinite(taken[f]):
                    dup += 1
                    continue
                out[f], taken[f], conf[f] = pts[r], score[r], float(np.clip(score[r], 0.0, 1.0))
            valid = np.isfinite(taken)
            hands.append(HandTrack(side=side, timestamps=t, keypoints=out, valid=valid, confidence=np.where(valid, conf, 0.0)))
            doubled[side] = dup
        camera = None
        if "focal_length" in d and "img_size" in d:
            f_px = float(_check(path, "focal_length", d["focal_length"], (), "f"))
            w, h = (float(v) for v in _check(path, "img_size", d["img_size"], (2,), "fiu"))
            camera = Camera(intrinsics=np.array([[f_px, 0, w / 2], [0, f_px, h / 2], [0, 0, 1.0]]), width=int(w), height=int(h))
        prov = {
            "dataset": f"HaMeR / WiLoR predictions {path.name}",
            "license": options.get("license") or "unknown (pass license=...)",
            "quaternion_order_read": "none: keypoint positions only",
            "frame_read": "OpenCV camera frame: pred_keypoints_3d + pred_cam_t_full",
            "demo_frame": "'camera'",
            "conversions": [
                "keypoints = pred_keypoints_3d + pred_cam_t_full (camera frame) [m]",
                "left-hand x already negated in the file" if flipped else "left-hand x negated (raw model output is mirrored)",
                f"timestamps frame / fps with fps={fps:g}",
                check_clock(path, t),
                f"crops of an already-filled (frame, side) dropped (lower score): {doubled}",
            ],
            "frames": T,
        }
        return HOIDemo(timestamps=t, hands=tuple(hands), camera=camera, frame="camera", provenance=prov)

    def describe(self) -> dict[str, str]:
        return {
            "format": ".npz: frame, is_right, pred_keypoints_3d (N,21,3), pred_cam_t_full (N,3), left_flipped_back [, score, "
            "focal_length, img_size]",
            "quaternion_order": "none read (positions only)",
            "frame": "camera (OpenCV)",
            "conversions": "keypoints + camera translation, left x un-mirrored when needed, best crop per (frame, side)",
            "options": "fps=30.0, license=None",
        }
