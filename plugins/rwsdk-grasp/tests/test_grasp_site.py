"""robowheel_grasp(grasp_site=True) on the real TACO take, checked against the roller's mesh by ray casts.

The site is chosen from sampled surface points (widths over directions); the checks here measure the mesh
independently: chords by ray casting through the site (trimesh's ray-triangle intersector), the surface
distance by trimesh's closest points. The roller's handle is 2.3-2.7 cm thick (a closed rim on a 3.6 mm wall)
and 10 cm wide; the hand holds it there (docs/simulation.md, "Real captures").
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import rwsdk
from rwsdk.errors import ValidationError

ROOT = Path(__file__).resolve().parents[3]
TAKE = ROOT / "plugins" / "rwsdk-readers" / "tests" / "data" / "hoi_taco" / "taco_20231104_010.npz"

pytestmark = [
    pytest.mark.filterwarnings("ignore::UserWarning"),  # the reader's mirrored-mesh note, gripper_pose's z flip
    pytest.mark.skipif(not TAKE.is_file(), reason=f"TACO take not found at {TAKE}"),
]


@pytest.fixture(scope="module")
def canon() -> rwsdk.HOIDemo:
    pytest.importorskip("trimesh")
    if "hoi_npz" not in {r.name for r in rwsdk.list_plugins("reader")}:
        pytest.skip("the hoi_npz reader (rwsdk-readers) is not installed")
    return rwsdk.canonicalize(rwsdk.load_demo(TAKE))[0]


@pytest.fixture(scope="module")
def estimator():
    return rwsdk.get_plugin("estimator", "robowheel_grasp")


def extent(mesh, centre: np.ndarray, direction: np.ndarray, radius: float) -> tuple[float, float]:
    """(lowest, highest) [m] offset along the unit ``direction`` from ``centre`` of the mesh surface crossed by rays
    parallel to ``direction`` through a grid of points within ``radius`` of ``centre`` (trimesh ray casts)."""
    u = np.cross(direction, [1.0, 0.0, 0.0] if abs(direction[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(direction, u)
    grid = [centre + a * u + b * v for a in np.linspace(-radius, radius, 9) for b in np.linspace(-radius, radius, 9)]
    grid = np.array([p for p in grid if np.linalg.norm(p - centre) <= radius])
    origins = grid - 0.5 * direction
    hits, _, _ = mesh.ray.intersects_location(origins, np.tile(direction, (len(grid), 1)), multiple_hits=True)
    s = (np.asarray(hits) - centre) @ direction
    near = np.linalg.norm((np.asarray(hits) - centre) - s[:, None] * direction, axis=1) <= radius
    s = s[near & (np.abs(s) <= radius)]
    return float(s.min()), float(s.max())


def ray_back(mesh, point: np.ndarray, direction: np.ndarray) -> float:
    """[m] from ``point`` to the nearest surface crossing along ``direction`` (a ray cast)."""
    hits, _, _ = mesh.ray.intersects_location(point[None], direction[None], multiple_hits=True)
    s = (np.asarray(hits).reshape(-1, 3) - point) @ direction
    return float(s[s > 1e-9].min())


def test_site_is_inside_the_handle_plate_and_closes_across_it(canon, estimator):
    import trimesh

    g = estimator.estimate(canon, side="right", grasp_site=True)
    (rec,) = g.metadata["grasp_site"]
    assert rec["reason"] == "" and rec["contact_points"] > 100
    obj = canon.object("roller")
    mesh = obj.load_mesh()
    site = np.asarray(rec["position_in_object_m"])
    y = np.asarray(rec["closing_axis_in_object"])
    z = np.asarray(rec["approach_axis_in_object"])
    assert abs(float(y @ z)) < 1e-9
    # across the handle: the ray-cast extent of the mesh along the closing axis within site_patch (3 cm) of the site
    # is 2.0-2.8 cm (the handle's closed rim above the site and the 3.6 mm wall beside it) and the site sits on its
    # centre (on its own line only the wall is crossed: the jaws close on the rim and the wall's outer face)
    lo, hi = extent(mesh, site, y, 0.03)
    assert 0.020 <= hi - lo <= 0.028, (lo, hi)
    assert abs(0.5 * (lo + hi)) < 0.003
    assert rec["local_width_m"] == pytest.approx(hi - lo, abs=0.004)
    # the human's closing axis runs along the handle's 10 cm width (what the fingers would have closed on)
    k = rec["grasp_frame"] + 5
    plain = estimator.estimate(canon, side="right").ee_poses[k]
    human_y = np.linalg.solve(obj.poses[k], plain)[:3, 1]
    hlo, hhi = extent(mesh, site, human_y / np.linalg.norm(human_y), 0.05)
    assert hhi - hlo > 0.06
    # the TCP sits site_depth = 1 cm behind the surface where the approach line enters the mesh
    assert ray_back(mesh, site, -z) == pytest.approx(0.01, abs=0.003)
    # the human's TCP was outside the mesh (1-2 cm beside the handle)
    _, dist, _ = trimesh.proximity.closest_point(mesh, np.linalg.solve(obj.poses[k], plain)[None, :3, 3])
    assert float(dist[0]) > 0.008 and rec["human_tcp_to_surface_m"] > 0.008
    # the gripper rides with the roller through the hold: the same pose in the roller's frame on every hold frame
    a, b = rec["grasp_frame"], rec["release_frame"]
    rel = np.linalg.solve(obj.poses[a : b + 1], g.ee_poses[a : b + 1])
    assert np.abs(rel - rel[0]).max() < 1e-9
    assert np.allclose(rel[0][:3, 3], site) and np.allclose(rel[0][:3, 1], y)
    # a straight approach: the last second before closing moves along the approach axis only
    fps = 30.0
    for j in range(max(0, a - int(fps)), a):
        r = np.linalg.solve(obj.poses[a], g.ee_poses[j])
        off = r[:3, 3] - site
        assert np.linalg.norm(off - (off @ z) * z) < 1e-6 and off @ z <= 1e-9
        assert np.allclose(r[:3, :3], rel[0][:3, :3], atol=1e-9)


def test_site_options_are_checked(canon, estimator):
    with pytest.raises(ValidationError, match="site_depth"):
        estimator.estimate(canon, side="right", grasp_site=True, site_depth=-0.01)
    with pytest.raises(ValidationError, match="grasp_site=True"):
        estimator.estimate(canon, side="right", site_depth=0.02)
    with pytest.raises(ValidationError, match="align_closing"):
        estimator.estimate(canon, side="right", grasp_site=True, align_closing=True)
    with pytest.raises(ValidationError, match="grasp_site"):
        estimator.estimate(canon, side="right", grasp_site="yes")
    with pytest.raises(ValidationError, match="site_approach"):
        estimator.estimate(canon, side="right", grasp_site=True, site_approach="down")


def test_site_defaults_apply_only_with_the_site_on(canon, estimator):
    """site_defaults=True (an arm spec's [grasp] options): the site_* options tune the site when it is on and are left
    unused, named in the metadata, when it is off; the same options without the flag still refuse the site off."""
    spec = {"site_defaults": True, "site_approach": "surface", "site_depth": 0.012}
    off = estimator.estimate(canon, side="right", **spec)
    assert "not applied (grasp_site off)" in off.metadata["grasp_site"] and "site_depth" in off.metadata["grasp_site"]
    plain = estimator.estimate(canon, side="right")
    assert np.allclose(off.ee_poses, plain.ee_poses, equal_nan=True) and np.allclose(off.closure, plain.closure)
    (on,) = estimator.estimate(canon, side="right", grasp_site=True, **spec).metadata["grasp_site"]
    (direct,) = estimator.estimate(canon, side="right", grasp_site=True, site_approach="surface",
                                   site_depth=0.012).metadata["grasp_site"]  # fmt: skip
    assert on["options"]["site_approach"] == "surface" and on["options"]["site_depth"] == 0.012
    assert np.allclose(on["position_in_object_m"], direct["position_in_object_m"])
    with pytest.raises(ValidationError, match="site_defaults"):
        estimator.estimate(canon, side="right", site_defaults="yes")


def test_surface_approach_enters_square_to_the_face(canon, estimator):
    """site_approach="surface": the approach axis is the inward normal of the face the approach line enters through
    (the rim's top here), checked by a ray cast from outside along it: the face it meets is square to it."""
    (rec,) = estimator.estimate(canon, side="right", grasp_site=True, site_approach="surface").metadata["grasp_site"]
    (human,) = estimator.estimate(canon, side="right", grasp_site=True).metadata["grasp_site"]
    mesh = canon.object("roller").load_mesh()
    z, y = np.asarray(rec["approach_axis_in_object"]), np.asarray(rec["closing_axis_in_object"])
    site = np.asarray(rec["position_in_object_m"])
    hits, _, tri = mesh.ray.intersects_location((site - 0.3 * z)[None], z[None], multiple_hits=True)
    first = int(np.argmin((np.asarray(hits) - site) @ z))
    normal = mesh.face_normals[tri[first]]
    normal = normal - (normal @ y) * y
    assert abs(float(normal @ z)) / np.linalg.norm(normal) > np.cos(np.radians(2.0))  # (the site was re-centred after)
    assert abs(float(y @ z)) < 1e-9
    assert np.degrees(np.arccos(np.clip(z @ np.asarray(human["approach_axis_in_object"]), -1, 1))) > 5  # it turned


def test_site_needs_a_mesh(canon, estimator):
    import dataclasses

    obj = canon.object("roller")
    bare = dataclasses.replace(canon, objects=(dataclasses.replace(obj, mesh=None),))
    g = estimator.estimate(bare, side="right", grasp_site=True)
    assert g.metadata["grasp_site"] == "not applied: object 'roller' has no mesh"
