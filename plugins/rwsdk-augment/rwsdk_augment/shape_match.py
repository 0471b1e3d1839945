"""Shape similarity and principal-axes alignment of meshes (for the ``object_swap`` augmenter).

Convention: lower S = more similar,
S = a * Chamfer + b * (1 - IoU_AABB) + c * (1 - Jaccard(tags)),
with both meshes first expressed in their principal frame (:func:`principal_frame`) and normalised to a unit
AABB (centred on the AABB centre, uniformly scaled so the longest AABB edge is 1; aspect ratios are kept).
Chamfer is the symmetric mean nearest-neighbour distance between seeded surface samples (scipy cKDTree),
mean_a min_b |a - b| + mean_b min_a |a - b| (unit-AABB units). Jaccard of two empty tag sets is 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import ValidationError

N_SAMPLES = 2048
DEGENERATE = 0.05  # relative variance gap under which two principal axes count as degenerate


def _tightest_in_plane(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """2x2 rotation of the (N, 2) points' axes giving the smallest axis-aligned rectangle (first 1-degree minimum)."""
    best, best_area = np.eye(2), np.inf
    for a in np.deg2rad(np.arange(90.0)):
        c, s = np.cos(a), np.sin(a)
        rot = np.array([[c, -s], [s, c]])
        q = p @ rot
        area = float(np.prod(q.max(0) - q.min(0)))
        if area < best_area - 1e-12:
            best, best_area = rot, area
    return best


def surface_samples(mesh: Any, n: int = N_SAMPLES, seed: int = 0) -> NDArray[np.float64]:
    """(n, 3) [m] area-weighted surface samples (seeded: the same mesh and seed give the same points)."""
    import trimesh

    if len(mesh.faces) == 0 or not mesh.area > 0:
        raise ValidationError("object_swap.mesh", "a mesh with faces of positive area", f"{len(mesh.faces)} faces")
    pts, _ = trimesh.sample.sample_surface(mesh, n, seed=seed)
    return np.asarray(pts, dtype=float)


def principal_frame(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """4x4 pose of the principal frame in the points' frame: origin the centroid, axes by decreasing variance.

    Two variances within :data:`DEGENERATE` (relative) leave the axes in their plane arbitrary; there the axes are
    turned (1 degree grid over 90 degrees) to the orientation with the smallest 2-D bounding rectangle.
    Sign ambiguity resolved deterministically: axes 1 and 2 point to the side with positive third moment
    (skewness) of the projected points (when |skew| < 1e-9 of the spread^3, to the side of the farthest point);
    axis 3 = axis 1 x axis 2 (right-handed).
    """
    c = points.mean(axis=0)
    x = points - c
    w, v = np.linalg.eigh(x.T @ x / len(x))
    w, axes = w[np.argsort(w)[::-1]], v[:, np.argsort(w)[::-1]]
    for i, j in ((0, 1), (1, 2)):  # near-equal variances: axes in that plane are arbitrary, pick the tightest box
        if w[j] > (1.0 - DEGENERATE) * w[i]:
            axes[:, [i, j]] = axes[:, [i, j]] @ _tightest_in_plane(x @ axes[:, [i, j]])
    for k in range(2):
        p = x @ axes[:, k]
        skew = float(np.mean(p**3))
        if abs(skew) < 1e-9 * max(float(np.std(p)) ** 3, 1e-30):
            skew = float(p[np.argmax(np.abs(p))])
        if skew < 0:
            axes[:, k] *= -1.0
    axes[:, 2] = np.cross(axes[:, 0], axes[:, 1])
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = axes, c
    return T


def to_frame(points: NDArray[np.float64], T: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, 3) points expressed in the frame whose pose is ``T`` (i.e. inv(T) applied)."""
    return (points - T[:3, 3]) @ T[:3, :3]


def unit_aabb(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, 3) points centred on their AABB centre and scaled so the longest AABB edge is 1."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    return (points - 0.5 * (lo + hi)) / max(float((hi - lo).max()), 1e-12)


def chamfer(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    """Symmetric Chamfer distance mean_a min_b |a-b| + mean_b min_a |a-b| of (N, 3) and (M, 3) point sets."""
    from scipy.spatial import cKDTree

    return float(cKDTree(b).query(a)[0].mean() + cKDTree(a).query(b)[0].mean())


def aabb_iou(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    """IoU of the axis-aligned bounding boxes of two (N, 3) point sets, in [0, 1]."""
    lo = np.maximum(a.min(0), b.min(0))
    hi = np.minimum(a.max(0), b.max(0))
    inter = float(np.prod(np.clip(hi - lo, 0.0, None)))
    va, vb = float(np.prod(np.ptp(a, 0))), float(np.prod(np.ptp(b, 0)))
    union = va + vb - inter
    return inter / union if union > 0 else 0.0


def jaccard(a: tuple[str, ...] | set[str], b: tuple[str, ...] | set[str]) -> float:
    """|A & B| / |A | B| of two tag sets (0 when both are empty)."""
    sa, sb = set(a), set(b)
    return len(sa & sb) / len(sa | sb) if sa | sb else 0.0


@dataclass(frozen=True)
class Similarity:
    """S and its terms: ``chamfer`` (unit-AABB units), ``iou`` and ``jaccard`` in [0, 1]; lower S = more similar."""

    S: float
    chamfer: float
    iou: float
    jaccard: float


def canonical_points(mesh: Any, n: int = N_SAMPLES, seed: int = 0) -> NDArray[np.float64]:
    """(n, 3) seeded surface samples in the mesh's principal frame, unit-AABB normalised."""
    pts = surface_samples(mesh, n, seed)
    return unit_aabb(to_frame(pts, principal_frame(pts)))


def similarity(
    pa: NDArray[np.float64],
    tags_a: tuple[str, ...],
    pb: NDArray[np.float64],
    tags_b: tuple[str, ...],
    a: float = 1.0,
    b: float = 0.5,
    c: float = 0.2,
) -> Similarity:
    """S between two shapes given their :func:`canonical_points` (N, 3) and tags; weights a, b, c >= 0."""
    for k, v in (("a", a), ("b", b), ("c", c)):
        if not (np.isfinite(v) and v >= 0):
            raise ValidationError(f"object_swap.weights.{k}", "a finite number >= 0", repr(v))
    ch, iou, jac = chamfer(pa, pb), aabb_iou(pa, pb), jaccard(tags_a, tags_b)
    return Similarity(a * ch + b * (1.0 - iou) + c * (1.0 - jac), ch, iou, jac)


def bind_to_source(sub_mesh: Any, src_mesh: Any, n: int = N_SAMPLES, seed: int = 0) -> Any:
    """Copy of ``sub_mesh`` aligned by principal axes to ``src_mesh``'s AABB and scaled per axis to fill it.

    The source's AABB lives in the source object's frame (where its poses place it), so the substitute's
    principal axes (largest variance first) are mapped onto the source's AABB axes sorted by extent (largest
    first; the third sign is chosen so the rotation is proper), then the substitute is scaled per axis and
    centred so its AABB equals the source's (same centre and extents [m]). The result is in the source object's
    frame: the source's poses and the hand trajectory apply unchanged.
    """
    pu = surface_samples(sub_mesh, n, seed)
    qu = to_frame(np.asarray(sub_mesh.vertices, float), principal_frame(pu))  # substitute in its principal frame
    lo_s, hi_s = np.asarray(src_mesh.bounds[0], float), np.asarray(src_mesh.bounds[1], float)
    order = np.argsort(-(hi_s - lo_s), kind="stable")  # source axes by decreasing extent
    P = np.zeros((3, 3))
    P[order, np.arange(3)] = 1.0  # principal axis j -> source axis order[j]
    if np.linalg.det(P) < 0:
        P[:, 2] *= -1.0
    q = qu @ P.T  # substitute rotated into the source frame (origin at its centroid)
    lo_u, hi_u = q.min(0), q.max(0)
    scale = (hi_s - lo_s) / np.maximum(hi_u - lo_u, 1e-12)
    out = sub_mesh.copy()
    out.vertices = (q - 0.5 * (lo_u + hi_u)) * scale + 0.5 * (lo_s + hi_s)
    return out
