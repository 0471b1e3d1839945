"""Raw MediaPipe detections -> :class:`rwsdk.HOIDemo` with one :class:`HandTrack` per side found.

Three placements, recorded in ``provenance["lifting"]``:

- ``"wrist_relative"`` (RGB alone): keypoints are MediaPipe's world landmarks minus the wrist,
  scaled by ``hand_scale``, rotated from camera axes into a *level-camera world* (x = camera right,
  y = optical axis, z = camera up; i.e. the camera is assumed level) with the wrist fixed at the
  world origin on every frame. Frame ``"world"``. The hand's rotation and finger articulation are
  observed; its translation is not.
- ``"intrinsics"``: metric camera-frame 3D, the translation solved from the 2D landmarks and
  the intrinsics (:func:`rwsdk_mediapipe.lifting.translation_from_intrinsics`).
- ``"depth"``: metric camera-frame 3D, the translation from aligned depth maps.

The last two give frame ``"camera"`` with ``Camera.T_world_camera`` = the given pose or the
level-camera rotation at the world origin, so ``rwsdk.canonicalize`` can lift them.

Scale assumption: MediaPipe's world landmarks are metric for the hand size the model learned
(an adult hand: wrist -> middle MCP about 9 cm); a monocular image cannot tell a small near hand
from a large far one, so the size is MediaPipe's unless ``hand_scale`` says otherwise.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import WRIST, make_pose
from rwsdk.core.demo import Camera, HOIDemo
from rwsdk.core.hand import HandTrack
from rwsdk_mediapipe.handedness import pick_side, side_codes
from rwsdk_mediapipe.lifting import pixels, translation_from_depth, translation_from_intrinsics
from rwsdk_mediapipe.palm_frame import wrist_poses
from rwsdk_mediapipe.runner import RawDetections

R_WORLD_CAMERA_LEVEL = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
"""Level camera: camera x (right) -> world x, camera z (forward) -> world y, camera y (down) -> world -z."""
SIDES = ("left", "right")


def build_demo(
    raw: RawDetections,
    timestamps: NDArray[np.float64],
    *,
    mirrored: bool = False,
    hand_scale: float = 1.0,
    intrinsics: NDArray[np.float64] | None = None,
    depth: NDArray[np.float64] | None = None,
    T_world_camera: NDArray[np.float64] | None = None,
    provenance: dict[str, Any] | None = None,
) -> HOIDemo:
    """Assemble the demo (options as in :meth:`rwsdk_mediapipe.MediaPipeHands.estimate`)."""
    codes = side_codes(raw.label, mirrored)
    lifting = "depth" if depth is not None else "intrinsics" if intrinsics is not None else "wrist_relative"
    hands, stats = [], {}
    for code, side in enumerate(SIDES):
        slot, doubled = pick_side(codes, raw.score, code)
        found = slot >= 0
        if not found.any():
            continue
        rows = np.arange(raw.num_frames)
        s = np.where(found, slot, 0)
        world = np.where(found[:, None, None], raw.world_landmarks[rows, s], np.nan)
        uv = pixels(np.where(found[:, None, None], raw.image_landmarks[rows, s], np.nan), raw.width, raw.height)
        score = np.where(found, raw.score[rows, s], 0.0)
        rel = (world - world[:, WRIST : WRIST + 1]) * hand_scale
        if lifting == "wrist_relative":
            kp = rel @ R_WORLD_CAMERA_LEVEL.T
        else:
            K = np.asarray(intrinsics, dtype=float)
            t = translation_from_depth(rel, uv, K, depth) if depth is not None else translation_from_intrinsics(rel, uv, K)
            kp = rel + t[:, None, :]
        valid = found & np.isfinite(kp).all(axis=(1, 2))
        kp[~valid] = np.nan
        hands.append(
            HandTrack(
                side=side,
                timestamps=timestamps,
                keypoints=kp,
                valid=valid,
                confidence=np.where(valid, np.clip(score, 0.0, 1.0), 0.0),
                wrist_pose=wrist_poses(kp, valid),
            )
        )
        stats[side] = {
            "detected_frames": int(found.sum()),
            "valid_frames": int(valid.sum()),
            "frames_with_two_detections_of_this_side": doubled,
        }
        if lifting == "depth":
            stats[side]["frames_without_depth_at_the_palm"] = int((found & ~valid).sum())
    if lifting == "wrist_relative":
        camera = Camera(width=raw.width, height=raw.height)
        frame = "world"
    else:
        Twc = make_pose(R_WORLD_CAMERA_LEVEL, np.zeros(3)) if T_world_camera is None else np.asarray(T_world_camera, float)
        camera = Camera(np.asarray(intrinsics, float), Twc, raw.width, raw.height)
        frame = "camera"
    prov = dict(provenance or {})
    prov.update(_placement_notes(lifting, hand_scale, mirrored, T_world_camera is None))
    prov["hands_found"] = stats
    return HOIDemo(timestamps=timestamps, hands=tuple(hands), camera=camera, frame=frame, provenance=prov)


def _placement_notes(lifting: str, hand_scale: float, mirrored: bool, level_default: bool) -> dict[str, Any]:
    scale = (
        f"hand size is MediaPipe's learned metric hand size x hand_scale={hand_scale:g} "
        "(monocular RGB cannot observe the person's real hand size)"
    )
    notes: dict[str, Any] = {
        "lifting": lifting,
        "scale_assumption": scale,
        "handedness": (
            "MediaPipe labels kept (mirrored=True: the footage is mirrored like a selfie preview)"
            if mirrored
            else "MediaPipe 'Left' -> right, 'Right' -> left (mirrored=False: MediaPipe assumes mirrored input)"
        ),
        "wrist_pose": "palm frame: x wrist->middle MCP, z = (index MCP - wrist) x (pinky MCP - wrist), y = z x x",
    }
    if lifting == "wrist_relative":
        notes["demo_frame"] = (
            "'world' = level-camera frame (x camera right, y camera forward, z camera up; camera assumed level), "
            "wrist fixed at the origin: no global hand translation is observed from RGB alone"
        )
    else:
        notes["demo_frame"] = "'camera' = OpenCV camera frame (x right, y down, z forward) [m]" + (
            "; Camera.T_world_camera = level camera at the world origin (assumed, no extrinsics given)" if level_default else ""
        )
        notes["translation"] = (
            "t_z: median over palm keypoints of depth minus MediaPipe's relative z (skin vs joint: ~1 cm bias); "
            "t_x, t_y: pinhole fit of the 21 points to their 2D positions at that t_z"
            if lifting == "depth"
            else "least-squares pinhole fit of MediaPipe's metric landmarks to their 2D positions "
            "(depth follows the scale assumption)"
        )
    return notes
