"""Hand-object contact from hand keypoints and the object's mesh surface.

A frame is *touching* when some hand keypoint lies within ``radius`` of the posed object mesh surface
(closest point on the triangles, not on the vertices). Default radius 0.01 m: MediaPipe-order joint
centres sit about half a finger thickness (7-10 mm) under the skin, fingertip keypoints on it, so a
finger resting on the surface puts a keypoint within ~1 cm of it.

Used by :mod:`rwsdk_grasp.grasp_object` to grow a hold over the frames where the hand already moves the
object but does not yet (or no longer) carry it rigidly: while the fingers close on it and drag it,
and while it settles on the table before the fingers leave it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import invert_pose
from rwsdk.core import ObjectTrack


def keypoint_surface_distance(obj: ObjectTrack, keypoints: NDArray[np.float64], frames: NDArray[np.int64]) -> NDArray[np.float64]:
    """Smallest keypoint-to-mesh-surface distance [m] on ``frames``: keypoints (T, 21, 3) [m] in the
    object's frame of reference (world or canonical) -> (len(frames),); NaN where a keypoint or the pose is NaN.

    Raises:
        ValidationError: the object has no mesh.
    """
    import trimesh  # a declared dependency, imported on first use (it is slow to import)

    frames = np.asarray(frames, dtype=np.int64)
    out = np.full(len(frames), np.nan)
    if len(frames) == 0:
        return out
    mesh = obj.load_mesh()
    inv = invert_pose(obj.poses[frames])
    local = np.einsum("tij,tkj->tki", inv[:, :3, :3], keypoints[frames]) + inv[:, None, :3, 3]
    ok = np.isfinite(local).all(axis=(1, 2))
    if ok.any():
        _, d, _ = trimesh.proximity.closest_point(mesh, local[ok].reshape(-1, 3))
        out[ok] = np.asarray(d).reshape(-1, keypoints.shape[1]).min(axis=1)
    return out
