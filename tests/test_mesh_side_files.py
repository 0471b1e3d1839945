"""A mesh from a stranger cannot make the SDK read files outside the mesh's folder (the trust boundary,
docs/add_your_robot.md and ARCHITECTURE.md): an OBJ's ``mtllib`` and an MTL's texture maps are opened by trimesh
through its FilePathResolver, which (trimesh 5.2.4, pinned) refuses names that resolve outside the mesh's folder,
``..`` and symlinks included. Every mesh the SDK loads goes through ``trimesh.load(path)``, so this pins that
behaviour: an upgrade that loosens it fails here."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

trimesh = pytest.importorskip("trimesh")

from rwsdk.core.object import ObjectTrack  # noqa: E402

TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"


SECRET_SIZE = (7, 5)  # trimesh's own default texture (when a face has uvs but no image) is 2 x 2


def _png(path: Path, rgb: tuple[int, int, int]) -> None:
    from PIL import Image

    Image.new("RGB", SECRET_SIZE, rgb).save(path)


def _read_the_file(mesh: object) -> bool:
    image = getattr(getattr(getattr(mesh, "visual", None), "material", None), "image", None)
    return image is not None and image.size == SECRET_SIZE


@pytest.mark.parametrize("ref", ["../outside.mtl", "ABSOLUTE", "link.mtl"])
def test_an_obj_material_outside_its_folder_is_never_read(tmp_path: Path, ref: str) -> None:
    outside = tmp_path / "outside.mtl"
    _png(tmp_path / "secret.png", (255, 0, 0))
    outside.write_text(f"newmtl m\nKd 1 0 0\nmap_Kd {tmp_path / 'secret.png'}\n")
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "link.mtl").symlink_to(outside)
    name = str(outside) if ref == "ABSOLUTE" else ref
    (pkg / "roller.obj").write_text(f"mtllib {name}\nusemtl m\n{TRIANGLE}")
    track = ObjectTrack(name="roller", timestamps=np.zeros(1), poses=np.eye(4)[None], mesh=str(pkg / "roller.obj"))
    mesh = track.load_mesh()
    assert len(mesh.faces) == 1  # the geometry loads ...
    assert not _read_the_file(mesh)  # ... but nothing from outside the folder was opened


def test_a_texture_map_outside_the_folder_is_not_read_but_one_inside_is(tmp_path: Path) -> None:
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    _png(tmp_path / "secret.png", (255, 0, 0))
    _png(pkg / "inside.png", (0, 255, 0))
    (pkg / "a.mtl").write_text(f"newmtl m\nmap_Kd {tmp_path / 'secret.png'}\n")
    (pkg / "a.obj").write_text(f"mtllib a.mtl\nusemtl m\n{TRIANGLE}")
    (pkg / "b.mtl").write_text("newmtl m\nmap_Kd ../secret.png\n")
    (pkg / "b.obj").write_text(f"mtllib b.mtl\nusemtl m\n{TRIANGLE}")
    (pkg / "c.mtl").write_text("newmtl m\nmap_Kd inside.png\n")
    (pkg / "c.obj").write_text(f"mtllib c.mtl\nusemtl m\n{TRIANGLE}")
    for name in ("a.obj", "b.obj"):
        assert not _read_the_file(trimesh.load(str(pkg / name))), name
    image = trimesh.load(str(pkg / "c.obj")).visual.material.image  # the resolver does read inside the folder
    assert image is not None and image.size == SECRET_SIZE and image.convert("RGB").getpixel((0, 0)) == (0, 255, 0)
