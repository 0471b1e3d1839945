"""The ``object_scale_from_depth`` estimator: metric scale of an unscaled mesh from masked depth."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from rwsdk.core.validation import as_array, check_finite, check_poses
from rwsdk.errors import ValidationError
from rwsdk_physical.depth_points import backproject, robust_bounds


@dataclass(frozen=True, eq=False)
class DepthObservation:
    """What the estimator reads: T frames of depth and object masks, one camera.

    Attributes:
        depth: (T, H, W) [m] z-depth (0 / NaN: no measurement).
        masks: (T, H, W) bool, the object's pixels.
        intrinsics: (3, 3) K [px].
        mesh: a ``trimesh.Trimesh`` of the object in its own frame, in unknown units.
        T_camera_object: optional (T, 4, 4) object poses in the camera frame (scale-free: the
            rotation and the direction of travel are what matter; translations in metres). None: the
            object is static in the camera frame and the points are compared with the mesh through
            their oriented bounding boxes.
    """

    depth: NDArray[np.float64]
    masks: NDArray[np.bool_]
    intrinsics: NDArray[np.float64]
    mesh: Any
    T_camera_object: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        d = as_array("DepthObservation.depth", self.depth, (None, None, None))
        m = as_array("DepthObservation.masks", self.masks, d.shape, bool)
        K = as_array("DepthObservation.intrinsics", self.intrinsics, (3, 3))
        check_finite("DepthObservation.intrinsics", K)
        if self.T_camera_object is not None:
            P = as_array("DepthObservation.T_camera_object", self.T_camera_object, (None, 4, 4), n=len(d))
            check_poses("DepthObservation.T_camera_object", P)
            object.__setattr__(self, "T_camera_object", P)
        if not hasattr(self.mesh, "vertices") or len(self.mesh.vertices) < 4:
            raise ValidationError("DepthObservation.mesh", "a trimesh.Trimesh with vertices", type(self.mesh).__name__)
        object.__setattr__(self, "depth", d)
        object.__setattr__(self, "masks", m)
        object.__setattr__(self, "intrinsics", K)


@dataclass(frozen=True, eq=False)
class ScaleEstimate:
    """Result: ``scale`` multiplies the mesh to metres; ``points_per_frame`` (T,) back-projected pixels;
    ``bounds`` (2, 3) [m] robust box of the points (object frame, or their oriented frame);
    ``diagonal_points`` / ``diagonal_mesh``: the two diagonals whose ratio is ``scale``; ``mesh`` the scaled copy."""

    scale: float
    points_per_frame: NDArray[np.int64]
    bounds: NDArray[np.float64]
    diagonal_points: float
    diagonal_mesh: float
    mesh: Any


class ObjectScaleFromDepth:
    """Scale = robust bounding-box diagonal of the aggregated depth points / the mesh's bounding-box diagonal.

    Options: ``mad_k`` (default 3.0) and ``clip`` [%] (default 0.5), see :func:`robust_bounds`;
    ``min_points`` (default 100) below which a :class:`ValidationError` is raised."""

    name = "object_scale_from_depth"
    capabilities: ClassVar[frozenset[str]] = frozenset()  # reads a DepthObservation: neither demo_input nor sample_input

    def estimate(self, inputs: DepthObservation, **options: Any) -> ScaleEstimate:
        if not isinstance(inputs, DepthObservation):
            raise ValidationError("inputs", "a DepthObservation", type(inputs).__name__)
        k, clip, min_points = (
            float(options.pop("mad_k", 3.0)),
            float(options.pop("clip", 0.5)),
            int(options.pop("min_points", 100)),
        )
        if options:
            raise ValidationError("ObjectScaleFromDepth options", "among mad_k, clip, min_points", f"{sorted(options)}")
        clouds = []
        for t in range(len(inputs.depth)):
            p = backproject(inputs.depth[t], inputs.masks[t], inputs.intrinsics)
            if inputs.T_camera_object is not None:  # to the object frame: R^T (p - t)
                P = inputs.T_camera_object[t]
                p = (p - P[:3, 3]) @ P[:3, :3]
            clouds.append(p)
        counts = np.array([len(c) for c in clouds], dtype=np.int64)
        pts = np.concatenate(clouds)
        if len(pts) < min_points:
            raise ValidationError("DepthObservation.depth", f"at least {min_points} masked pixels with depth", f"{len(pts)}")
        mesh_pts = np.asarray(inputs.mesh.vertices, dtype=float)
        if inputs.T_camera_object is None:  # static object, unknown orientation: compare in oriented boxes
            pts, mesh_pts = _to_principal(pts), _to_principal(mesh_pts)
        bounds = robust_bounds(pts, k, clip)
        d_pts = float(np.linalg.norm(bounds[1] - bounds[0]))
        d_mesh = float(np.linalg.norm(mesh_pts.max(axis=0) - mesh_pts.min(axis=0)))
        scale = d_pts / d_mesh
        return ScaleEstimate(scale, counts, bounds, d_pts, d_mesh, inputs.mesh.copy().apply_scale(scale))


def _to_principal(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, 3) points in their principal-axis frame (centred, axes of the covariance's eigenvectors)."""
    c = points - np.median(points, axis=0)
    _, vecs = np.linalg.eigh(np.cov(c.T))
    return c @ vecs
