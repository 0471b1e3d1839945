"""Give a camera-frame demo the camera trajectory read from a SLAM / SfM output."""

from __future__ import annotations

import numpy as np

from rwsdk.core.demo import Camera, HOIDemo
from rwsdk.errors import FrameMismatchError, LengthMismatchError, ValidationError

TIME_TOL_S = 1e-3


def with_camera_trajectory(demo: HOIDemo, trajectory: HOIDemo, match_timestamps: bool = False) -> HOIDemo:
    """``demo`` (frame ``"camera"``) with ``Camera.T_world_camera`` (T, 4, 4) taken from ``trajectory``.

    ``trajectory`` is a camera-only demo (``colmap`` or ``tum_trajectory`` reader) of the same
    video. Frames are matched one to one by index; with ``match_timestamps`` the timestamps must
    also agree within 1 ms. The demo keeps its own intrinsics when it has them. Afterwards
    ``rwsdk.lift_to_world`` / ``canonicalize`` express it in the trajectory's world.
    """
    if demo.frame != "camera":
        raise FrameMismatchError("camera", demo.frame, "with_camera_trajectory")
    cam = trajectory.camera
    if cam is None or cam.T_world_camera is None:
        raise ValidationError("trajectory.camera.T_world_camera", "a camera trajectory", "None")
    T = np.asarray(cam.T_world_camera)
    T = np.broadcast_to(T, (trajectory.num_frames, 4, 4)) if T.ndim == 2 else T
    if len(T) != demo.num_frames:
        raise LengthMismatchError("trajectory camera poses", f"{demo.num_frames} frames (the demo's)", f"{len(T)}")
    if match_timestamps:
        worst = float(np.abs((trajectory.timestamps - trajectory.timestamps[0]) - (demo.timestamps - demo.timestamps[0])).max())
        if worst > TIME_TOL_S:
            raise ValidationError(
                "trajectory.timestamps", f"the demo's timestamps within {TIME_TOL_S} s", f"off by {worst:.3g} s"
            )
    old = demo.camera
    K = old.intrinsics if old is not None and old.intrinsics is not None else cam.intrinsics
    w = old.width if old is not None and old.width else cam.width
    h = old.height if old is not None and old.height else cam.height
    prov = dict(demo.provenance)
    prov["camera_trajectory"] = trajectory.provenance.get("dataset", "given")
    return demo.replace(camera=Camera(K, np.array(T), w, h), provenance=prov)
