"""Project Aria MPS hand tracking: landmark order, the map to MediaPipe order, CSV column names.

Aria's 21 landmarks (``projectaria_tools`` ``mps::HandLandmark``; the CSV column
``*_landmark_{i}_device`` holds landmark ``i``)::

     0 thumb fingertip    1 index fingertip   2 middle fingertip   3 ring fingertip   4 pinky fingertip
     5 wrist              6 thumb intermediate                     7 thumb distal
     8 index proximal     9 index intermediate                    10 index distal
    11 middle proximal   12 middle intermediate                   13 middle distal
    14 ring proximal     15 ring intermediate                     16 ring distal
    17 pinky proximal    18 pinky intermediate                    19 pinky distal
    20 palm center

A finger's "proximal / intermediate / distal" landmark is the joint at the base of that phalanx,
i.e. MediaPipe's MCP / PIP / DIP. The thumb has two: "intermediate" is the thumb MCP and "distal"
the thumb IP (the sample files put it 8 cm from the wrist, 3.4 cm from the IP: not the CMC,
which sits about 3-4 cm from the wrist). Aria has no thumb CMC: MediaPipe keypoint 1 stays
missing (NaN, ``keypoint_valid`` False), never invented. Aria's palm center has no MediaPipe
counterpart and is dropped.
"""

from __future__ import annotations

from typing import Final

ARIA_LANDMARK_NAMES: Final = (
    "thumb_fingertip", "index_fingertip", "middle_fingertip", "ring_fingertip", "pinky_fingertip",
    "wrist", "thumb_intermediate", "thumb_distal",
    "index_proximal", "index_intermediate", "index_distal",
    "middle_proximal", "middle_intermediate", "middle_distal",
    "ring_proximal", "ring_intermediate", "ring_distal",
    "pinky_proximal", "pinky_intermediate", "pinky_distal",
    "palm_center",
)  # fmt: skip

# MediaPipe keypoint index -> Aria landmark index (None: Aria has no such point)
ARIA_INDEX_OF_MEDIAPIPE: Final[tuple[int | None, ...]] = (
    5,     # 0 wrist       <- wrist
    None,  # 1 thumb_cmc   <- (not tracked by Aria)
    6,     # 2 thumb_mcp   <- thumb_intermediate
    7,     # 3 thumb_ip    <- thumb_distal
    0,     # 4 thumb_tip   <- thumb_fingertip
    8, 9, 10, 1,     # 5-8 index mcp, pip, dip, tip
    11, 12, 13, 2,   # 9-12 middle
    14, 15, 16, 3,   # 13-16 ring
    17, 18, 19, 4,   # 17-20 pinky
)  # fmt: skip
TIMESTAMP_COLUMN: Final = "tracking_timestamp_us"


def confidence_column(side: str) -> str:
    return f"{side}_tracking_confidence"


def landmark_columns(side: str, i: int) -> list[str]:
    """Columns of Aria landmark ``i`` of ``side`` in ``hand_tracking_results`` [m, device frame]."""
    return [f"t{a}_{side}_landmark_{i}_device" for a in "xyz"]


def wrist_translation_columns(side: str) -> list[str]:
    """``hand_tracking_results``: translation of T_device_wrist [m]."""
    return [f"t{a}_{side}_device_wrist" for a in "xyz"]


def wrist_quaternion_columns(side: str) -> list[str]:
    """``hand_tracking_results``: rotation of T_device_wrist, scalar LAST (qx, qy, qz, qw)."""
    return [f"q{a}_{side}_device_wrist" for a in "xyzw"]


def wrist_position_columns(side: str) -> list[str]:
    """``wrist_and_palm_poses``: wrist position [m, device frame]."""
    return [f"t{a}_{side}_wrist_device" for a in "xyz"]


def normal_columns(side: str) -> list[str]:
    """v2 files: palm and wrist normals (dropped by the reader)."""
    return [f"n{a}_{side}_{part}_device" for part in ("palm", "wrist") for a in "xyz"]
