"""Parts of contact-aware retargeting: the movable palm's Jacobian, the surface query, the contact options."""

from __future__ import annotations

from importlib.resources import files

import numpy as np
import pytest

from hands_testlib import embodiment

trimesh = pytest.importorskip("trimesh")
ROLLER = files("rwsdk") / "samples" / "taco_20231104_010" / "roller.obj"


def test_palm_base_jacobian_matches_finite_differences() -> None:
    from rwsdk.embodiments.hand.kernels import points_and_jacobians
    from rwsdk.embodiments.hand.lm import points_with_base
    from rwsdk.embodiments.hand.palm_base import apply_base_jacobian, base_matrix

    emb = embodiment("inspire-right")
    k = emb.kinematics
    rng = np.random.default_rng(3)
    center = np.ascontiguousarray(emb.side_spec.wrist[:3, 3])
    for _ in range(5):
        q = rng.uniform(k.lower, k.upper)
        qb = np.concatenate([rng.uniform(-0.04, 0.04, 3), rng.uniform(-0.35, 0.35, 3)])
        pts, jac = points_and_jacobians(q, k.A, k.b, k.parents, k.placements, k.axes, k.ancestors, k.point_joint, k.point_local)
        moved, J = apply_base_jacobian(pts, jac, qb, center)
        x = np.concatenate([q, qb])
        M = base_matrix(qb, center)
        np.testing.assert_allclose(moved, pts @ M[:3, :3].T + M[:3, 3], atol=1e-12)  # the matrix form agrees
        eps = 1e-6
        for c in range(len(x)):
            dx = np.zeros(len(x))
            dx[c] = eps
            args = (center, k.A, k.b, k.parents, k.placements, k.axes, k.point_joint, k.point_local)
            fd = (points_with_base(x + dx, *args) - points_with_base(x - dx, *args)) / (2 * eps)
            np.testing.assert_allclose(J[:, :, c], fd, atol=1e-6)


def test_surface_query_equals_trimesh_closest_point() -> None:
    from rwsdk.embodiments.hand.surface import Surface

    mesh = trimesh.load(str(ROLLER), force="mesh")
    rng = np.random.default_rng(0)
    p = mesh.sample(1500, seed=1) + rng.normal(0.0, 0.01, (1500, 3))  # up to ~3 cm off the surface
    sd, _, normal = Surface.of(mesh).query(p)
    c, d, tri = trimesh.proximity.closest_point(mesh, p)
    err = np.abs(np.abs(sd) - d)
    assert np.mean(err < 1e-9) > 0.95 and np.quantile(err, 0.99) < 1e-5 and err.max() < 5e-4, (np.mean(err < 1e-9), err.max())
    side = np.sign(np.einsum("ij,ij->i", p - c, mesh.face_normals[tri]))
    assert np.mean(np.sign(sd) == side) > 0.995
    np.testing.assert_allclose(np.linalg.norm(normal, axis=1), 1.0, atol=1e-9)


def test_contact_options_are_checked() -> None:
    from rwsdk.errors import ValidationError

    emb = embodiment("allegro-right")
    from hands_testlib import sample_demo

    demo = sample_demo()
    with pytest.raises(ValidationError, match="contact_threshold"):
        emb.retarget(demo, contact=True, contact_threshold=0.02, contact_release=0.01)
    with pytest.raises(ValidationError, match="contact_palm"):
        emb.retarget(demo, contact=True, contact_palm="yes")
    with pytest.raises(ValidationError, match="PalmFreedom"):
        emb.retarget(demo, contact=True, contact_palm={"translate": 0.1})


def test_reflected_takes_a_demo_and_keeps_the_sides() -> None:
    from rwsdk.embodiments.hand.reflect import reflected
    from rwsdk.errors import ValidationError

    from hands_testlib import sample_demo

    with pytest.raises(ValidationError, match="HOIDemo"):
        reflected(np.zeros((3, 21, 3)))
    demo = sample_demo()
    ref = reflected(demo)
    assert [h.side for h in ref.hands] == [h.side for h in demo.hands]
    np.testing.assert_allclose(ref.hands[0].keypoints[..., 0], -demo.hands[0].keypoints[..., 0])
    np.testing.assert_allclose(ref.hands[0].keypoints[..., 1:], demo.hands[0].keypoints[..., 1:])
    assert "reflected about x = 0" in ref.provenance["conversions"][-1]
