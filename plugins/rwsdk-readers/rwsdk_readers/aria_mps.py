"""Reader for Project Aria MPS hand tracking CSVs (``hand_tracking_results`` and ``wrist_and_palm_poses``).

- ``hand_tracking_results[_v1|_v2].csv``: per hand a confidence, 21 landmarks in Aria's order and
  the wrist pose ``T_device_wrist`` (t + quaternion **xyzw**, scalar last). Landmarks are mapped to
  MediaPipe order with the table in :mod:`._aria_layout` (thumb CMC missing, palm center dropped);
  quaternions are reordered to wxyz (:func:`rwsdk.conventions.quat_xyzw_to_wxyz`), renormalised
  when within ``_aria_hands.QUATERNION_NORM_TOL`` of 1 (the CSV prints 6 digits), rejected beyond it.
- ``wrist_and_palm_poses[_v2].csv``: per hand a confidence and wrist / palm positions only. Only
  the wrist becomes a keypoint (``keypoint_valid`` marks just keypoint 0); the palm position and
  the v2 normals are dropped (not MediaPipe keypoints); no wrist orientation, so no wrist_pose.

A hand is tracked on a row when its confidence is > 0, as in projectaria_tools; the files write
-1 (or 0) and zeros otherwise. Such rows stay invalid: NaN keypoints, ``valid`` False.
Everything is in the Aria device frame: the demo's frame is ``"camera"`` (a head-mounted device
frame) and no device-to-world transform is known from these files. Timestamps: us -> s.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

from rwsdk.conventions import HAND_KEYPOINT_NAMES, HAND_SIDES
from rwsdk.core.demo import HOIDemo
from rwsdk.errors import FileFormatError
from rwsdk_readers import _aria_layout as L
from rwsdk_readers._aria_hands import results_hand, timestamps, wrist_palm_hand
from rwsdk_readers._common import check_clock, check_options, license_beside
from rwsdk_readers._csv import header_of, read_numeric_csv

OPTIONS = ("license",)
CANDIDATE_FILES = (
    "hand_tracking_results.csv", "hand_tracking_results_v2.csv", "hand_tracking_results_v1.csv",
    "wrist_and_palm_poses.csv", "wrist_and_palm_poses_v2.csv", "wrist_and_palm_poses_v1.csv",
)  # fmt: skip


def _is_mps_header(header: tuple[str, ...] | None) -> bool:
    return bool(header) and header[0] == L.TIMESTAMP_COLUMN and any(L.confidence_column(s) in header for s in HAND_SIDES)


def find_csv(path: Path) -> Path | None:
    """The CSV to read: ``path`` itself, or the first of :data:`CANDIDATE_FILES` in a folder
    (or its ``hand_tracking/`` subfolder) whose header is an MPS hand tracking header."""
    if path.is_file():
        return path
    for folder in (path, path / "hand_tracking"):
        for name in CANDIDATE_FILES:
            if (folder / name).is_file() and _is_mps_header(header_of(folder / name)):
                return folder / name
    return None


def _summary(folder: Path) -> dict[str, Any] | None:
    f = folder / "summary.json"
    if not f.is_file():
        return None
    try:
        return json.loads(f.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        warnings.warn(f"{f}: unreadable MPS summary ({exc}); not recorded", UserWarning, stacklevel=3)
        return None


class AriaMpsReader:
    """``rwsdk.readers`` plugin ``aria_mps``: MPS hand tracking CSV (or its folder) -> ``"camera"`` demo."""

    name = "aria_mps"

    def sniff(self, path: Path) -> bool:
        """A CSV (or a folder holding one) whose header starts with tracking_timestamp_us and has a tracking confidence."""
        try:
            path = Path(path)
            if path.is_file():
                return path.suffix.lower() == ".csv" and _is_mps_header(header_of(path))
            return path.is_dir() and find_csv(path) is not None
        except OSError:
            return False

    def read(self, path: Path, **options: Any) -> HOIDemo:
        """Read one MPS hand tracking CSV; a folder reads the first of :data:`CANDIDATE_FILES` found.

        Options:
            license: licence to record when no LICENSE file sits beside the CSV.
        """
        check_options(self.name, options, OPTIONS)
        path = Path(path)
        csv_path = find_csv(path)
        if csv_path is None:
            raise FileFormatError(path, f"no MPS hand tracking CSV here (looked for {', '.join(CANDIDATE_FILES)})")
        table = read_numeric_csv(csv_path, required=(L.TIMESTAMP_COLUMN,))
        if table.header[0] != L.TIMESTAMP_COLUMN:
            raise FileFormatError(
                csv_path, f"line 1: expected {L.TIMESTAMP_COLUMN!r} as the first column, got {table.header[0]!r}"
            )
        t = timestamps(table)
        clock = check_clock(csv_path, t, label=lambda i: f"line {int(table.lines[i])}")
        sides = [s for s in HAND_SIDES if table.has(L.confidence_column(s))]
        if not sides:
            raise FileFormatError(csv_path, "line 1: no left_tracking_confidence or right_tracking_confidence column")
        full = any(table.has(L.landmark_columns(s, 0)[0]) for s in sides)
        hands, qdev = [], 0.0
        for side in sides:
            if full:
                hand, dev = results_hand(table, side)
                hands.append(hand)
                qdev = max(qdev, dev)
            else:
                hands.append(wrist_palm_hand(table, side))
        has_pose = full and all(h.wrist_pose is not None for h in hands)
        has_normals = any(table.has(c) for s in sides for c in L.normal_columns(s))
        conversions = [
            "tracking_timestamp_us [us] -> timestamps [s] (x 1e-6)",
            clock,
            "confidence <= 0 rows -> valid False, keypoints NaN (the file's zeros are not used)",
        ]
        if full:
            conversions.append(
                "21 Aria landmarks -> MediaPipe order (table in rwsdk_readers._aria_layout); "
                "thumb_cmc missing, palm_center dropped"
            )
        else:
            conversions.append("wrist position -> keypoint 0 (keypoint_valid marks only the wrist); palm position dropped")
        if has_pose:
            conversions += [
                "wrist quaternion xyzw -> wxyz (quat_xyzw_to_wxyz)",
                f"quaternions renormalised (largest |norm - 1| = {qdev:.2e})",
                "T_device_wrist -> wrist_pose",
            ]
        if has_normals:
            conversions.append("palm / wrist normals (v2 columns) dropped")
        provenance = {
            "dataset": f"Project Aria MPS hand tracking ({csv_path.name})",
            "license": license_beside(csv_path, options.get("license")),
            "file": csv_path.name,
            "file_kind": "hand_tracking_results" if full else "wrist_and_palm_poses",
            "quaternion_order_read": "xyzw (scalar last: qx, qy, qz, qw_<side>_device_wrist)"
            if has_pose
            else "none: the file has no orientation",
            "frame_read": "Aria device frame (columns *_device) [m]",
            "demo_frame": "'camera' is the Aria head-mounted device frame; no device-to-world transform is known "
            "from these files (MPS SLAM closed_loop_trajectory.csv has it), so camera=None",
            "conversions": conversions,
            "landmark_map": {
                HAND_KEYPOINT_NAMES[i]: (None if a is None else L.ARIA_LANDMARK_NAMES[a])
                for i, a in enumerate(L.ARIA_INDEX_OF_MEDIAPIPE)
            }
            if full
            else {"wrist": "wrist"},
            "valid_frames": {h.side: h.num_valid for h in hands},
            "frames": len(t),
        }
        summary = _summary(csv_path.parent)
        if summary is not None:
            provenance["mps_summary"] = summary
        return HOIDemo(timestamps=t, hands=tuple(hands), frame="camera", provenance=provenance)

    def describe(self) -> dict[str, str]:
        return {
            "format": "Project Aria MPS hand tracking CSV: hand_tracking_results (v1/v2) or wrist_and_palm_poses (v1/v2)",
            "quaternion_order": "xyzw read (q*_device_wrist, scalar last), converted to wxyz",
            "frame": "Aria device frame -> demo frame 'camera'; no device-to-world transform known",
            "conversions": "us -> s; Aria landmark order -> MediaPipe (thumb CMC missing, palm center dropped); "
            "confidence <= 0 -> invalid, NaN; T_device_wrist -> wrist_pose; wrist-and-palm files: wrist keypoint only",
            "options": "license=None",
        }
