"""object_swap: similarity, principal-axes alignment, AABB binding, and replay of swapped demos on panda."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import trimesh
from rwsdk_augment import AugmentationRejected
from rwsdk_augment.mesh_library import LibraryEntry, load_library
from rwsdk_augment.object_swap import ObjectSwap, rank_library
from rwsdk_augment.shape_match import canonical_points, chamfer, principal_frame, similarity, surface_samples

import rwsdk
from rwsdk.errors import FileFormatError, ValidationError


@pytest.fixture(scope="module")
def demo():
    return rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=0))[0]


@pytest.fixture(scope="module")
def library():
    return load_library()


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def test_library_has_hot3d_and_primitives(library):
    names = {e.name for e in library}
    assert {
        "mouse",
        "keyboard",
        "cellphone",
        "primitive_box",
        "primitive_cylinder",
        "primitive_sphere",
        "primitive_capsule",
    } <= names
    mouse = next(e for e in library if e.name == "mouse")
    assert "electronics" in mouse.tags and mouse.source.endswith(".glb")
    assert 0.05 < mouse.mesh.extents.max() < 0.2  # metric HOT3D mesh [m]


@pytest.mark.parametrize("c", [0.0, 0.2])
def test_box_closer_to_box_than_sphere(c):
    src = trimesh.creation.box(extents=(0.05, 0.05, 0.08))
    box2 = trimesh.creation.box(extents=(0.052, 0.047, 0.085))
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.04)
    p = canonical_points(src)
    s_box = similarity(p, ("box",), canonical_points(box2), ("box",), c=c)
    s_sph = similarity(p, ("box",), canonical_points(sphere), ("sphere",), c=c)
    assert s_box.S < s_sph.S
    assert s_box.chamfer < 0.1 < s_sph.chamfer and s_box.iou > 0.85 > 0.5 > s_sph.iou  # 2048 samples: Chamfer floor ~0.05
    lib = [LibraryEntry("box2", box2, ("box",), "test"), LibraryEntry("sphere", sphere, ("sphere",), "test")]
    ranked = rank_library(src, ("box",), lib[::-1], weights=(1.0, 0.5, c))
    assert [e.name for e, _ in ranked] == ["box2", "sphere"] and ranked[0][1].S == pytest.approx(s_box.S)


def test_chamfer_self_zero_and_positive_otherwise(library):
    mouse = next(e for e in library if e.name == "mouse").mesh
    assert chamfer(canonical_points(mouse), canonical_points(mouse)) == 0.0
    cube = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    assert chamfer(canonical_points(mouse), canonical_points(cube)) > 0.05


def test_principal_axes_map_rotated_copy_back(library):
    rng = np.random.default_rng(3)
    mouse = next(e for e in library if e.name == "mouse").mesh
    R = _random_rotation(rng)
    M = np.eye(4)
    M[:3, :3], M[:3, 3] = R, rng.normal(0, 0.1, 3)
    rotated = mouse.copy()
    rotated.apply_transform(M)
    T0, T1 = principal_frame(surface_samples(mouse)), principal_frame(surface_samples(rotated))
    R_rec = T1[:3, :3] @ T0[:3, :3].T
    angle = np.degrees(np.arccos(np.clip((np.trace(R_rec.T @ R) - 1) / 2, -1, 1)))
    assert angle < 1.0, f"recovered rotation off by {angle:.3f} deg"
    assert np.allclose(T1[:3, 3], M[:3, :3] @ T0[:3, 3] + M[:3, 3], atol=1e-4)
    assert chamfer(canonical_points(mouse), canonical_points(rotated)) < 1e-3


def test_substitute_aabb_matches_source(demo, library):
    src = demo.objects[0].load_mesh()
    out = ObjectSwap().augment(demo, k=len(library), library=library, replay_check=False)
    assert len(out) == len(library)
    scores = [d.provenance["augmentation"][-1]["S"] for d in out]
    assert scores == sorted(scores)
    for d in out:
        obj = d.objects[0]
        assert isinstance(obj.mesh, trimesh.Trimesh) and obj.mesh is not src
        err = np.abs(obj.load_mesh().bounds - src.bounds).max()
        assert err < 1e-3, f"{obj.uid}: AABB off by {err * 1000:.3f} mm"
        assert np.array_equal(obj.poses, demo.objects[0].poses)
        rec = d.provenance["augmentation"][-1]
        assert rec["substitute"] == obj.uid and tuple(obj.tags) == next(e.tags for e in library if e.name == obj.uid)


def test_swapped_demo_replays_on_panda(demo, library):
    lib = [e for e in library if e.name != "primitive_box"]  # no same-shape substitute: the swap must change the shape
    kept = ObjectSwap().augment(demo, k=1, library=lib, embodiment="panda")
    assert len(kept) >= 1, "no substitute replayed"
    rec = kept[0].provenance["augmentation"][-1]
    assert rec["name"] == "object_swap" and rec["substitute"] != "primitive_box" and np.isfinite(rec["S"])
    assert kept[0].objects[0].uid == rec["substitute"]
    sphere = [e for e in library if e.name == "primitive_sphere"]  # squeezed into the upright box it tips over
    assert ObjectSwap().augment(demo, k=1, library=sphere, replay_check=False)
    assert ObjectSwap().augment(demo, k=1, library=sphere) == []


def test_registered_as_augmenter(demo):
    aug = rwsdk.get_plugin("augmenter", "object_swap")
    assert aug.name == "object_swap"
    out = aug.augment(demo, k=2, replay_check=False)
    assert [d.provenance["augmentation"][-1]["substitute"] for d in out] == ["primitive_box", "primitive_cylinder"]


def test_typed_errors(demo, tmp_path):
    with pytest.raises(ValidationError, match="library"):
        ObjectSwap().augment(demo, library=[])
    with pytest.raises(ValidationError, match="library"):
        load_library(None, primitives=False)
    no_mesh = demo.replace(objects=(dataclasses.replace(demo.objects[0], mesh=None),))
    with pytest.raises(AugmentationRejected, match=r"objects\[box\]\.mesh is None"):  # a skip with its reason
        ObjectSwap().augment(no_mesh, replay_check=False)
    with pytest.raises(ValidationError, match="canonical"):
        ObjectSwap().augment(rwsdk.generate_pick_and_place(seed=0))
    (tmp_path / "tags.json").write_text('{"a": {"tags": ["x"]}')
    with pytest.raises(FileFormatError, match="line 1"):
        load_library(tmp_path)
    with pytest.raises(FileFormatError, match="not found"):
        load_library(tmp_path / "missing")
