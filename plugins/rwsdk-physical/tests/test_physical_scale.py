"""Object scale from depth rendered by ray casting a known mesh, with noise and outliers added."""

from __future__ import annotations

import numpy as np
import pytest
from rwsdk_physical.depth_points import backproject
from rwsdk_physical.scale import DepthObservation, ObjectScaleFromDepth

from rwsdk.errors import ValidationError

W, H = 64, 48
K = np.array([[60.0, 0.0, 31.5], [0.0, 60.0, 23.5], [0.0, 0.0, 1.0]])


def _look_at(eye: np.ndarray) -> np.ndarray:
    """(4, 4) T_camera_object of a camera at ``eye`` (object frame) looking at the origin, OpenCV axes."""
    z = -eye / np.linalg.norm(eye)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    R_obj_cam = np.stack([x, np.cross(z, x), z], axis=1)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R_obj_cam.T, -R_obj_cam.T @ eye
    return T


def _render(mesh, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ray-cast z-depth (T, H, W) [m] and masks of ``mesh`` (object frame) seen from ``poses``."""
    v, u = np.mgrid[0:H, 0:W]
    dirs_cam = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u, float)], -1).reshape(-1, 3)
    depth = np.zeros((len(poses), H, W))
    for t, P in enumerate(poses):
        R, p = P[:3, :3].T, -P[:3, :3].T @ P[:3, 3]  # camera in the object frame
        locs, ray, _ = mesh.ray.intersects_location(np.tile(p, (len(dirs_cam), 1)), dirs_cam @ R.T, multiple_hits=False)
        z = ((locs - p) @ R)[:, 2]
        depth[t].reshape(-1)[ray] = z
    return depth, depth > 0


@pytest.fixture(scope="module")
def scene():
    import trimesh

    metric = trimesh.creation.cylinder(radius=0.035, height=0.11, sections=24)  # a mug-sized can [m]
    angles = np.linspace(0.0, 2 * np.pi, 8, endpoint=False)
    eyes = np.stack([0.35 * np.cos(angles), 0.35 * np.sin(angles), 0.12 * np.cos(3 * angles)], axis=1)
    poses = np.stack([_look_at(e) for e in eyes])
    depth, masks = _render(metric, poses)
    return metric, poses, depth, masks


def _corrupt(depth: np.ndarray, masks: np.ndarray, seed: int, outliers: float, noise: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    d = depth + rng.normal(0.0, noise, depth.shape) * masks
    bad = masks & (rng.random(depth.shape) < outliers)
    d[bad] = rng.uniform(0.05, 3.0, bad.sum())  # flying pixels / background leaking into the mask
    return d


@pytest.mark.parametrize("true_scale,seed", [(0.01, 0), (2.5, 1), (0.001, 2)])
def test_physical_scale_recovered_with_outliers(scene, true_scale: float, seed: int) -> None:
    metric, poses, depth, masks = scene
    unscaled = metric.copy().apply_scale(1.0 / true_scale)  # e.g. a mesh authored in cm / mm
    obs = DepthObservation(_corrupt(depth, masks, seed, outliers=0.05, noise=0.001), masks, K, unscaled, poses)
    est = ObjectScaleFromDepth().estimate(obs)
    assert abs(est.scale / true_scale - 1.0) < 0.02, est.scale / true_scale
    assert est.points_per_frame.min() > 200
    np.testing.assert_allclose(est.mesh.extents, metric.extents, rtol=0.02)


def test_physical_scale_outliers_matter(scene) -> None:
    """Without the MAD test and percentiles the same data gives a grossly wrong scale: the robustness is doing work."""
    metric, poses, depth, masks = scene
    obs = DepthObservation(_corrupt(depth, masks, 3, outliers=0.05, noise=0.001), masks, K, metric, poses)
    naive = ObjectScaleFromDepth().estimate(obs, mad_k=1e9, clip=0.0)
    assert naive.scale > 3.0
    assert abs(ObjectScaleFromDepth().estimate(obs).scale - 1.0) < 0.02


def test_physical_backprojection_inverts_projection() -> None:
    rng = np.random.default_rng(4)
    depth = rng.uniform(0.3, 1.0, (H, W))
    pts = backproject(depth, np.ones((H, W), bool), K)
    uv = pts @ K.T
    v, u = np.mgrid[0:H, 0:W]
    np.testing.assert_allclose(uv[:, :2] / uv[:, 2:], np.stack([u.ravel(), v.ravel()], 1), atol=1e-9)
    np.testing.assert_allclose(pts[:, 2], depth.ravel())


def test_physical_scale_typed_errors(scene) -> None:
    metric, poses, depth, masks = scene
    with pytest.raises(ValidationError, match="masks"):
        DepthObservation(depth, masks[:, :10], K, metric, poses)
    with pytest.raises(ValidationError, match="masked pixels"):
        ObjectScaleFromDepth().estimate(DepthObservation(depth, np.zeros_like(masks), K, metric, poses))
    with pytest.raises(ValidationError, match="DepthObservation"):
        ObjectScaleFromDepth().estimate({"depth": depth})
