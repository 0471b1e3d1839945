"""A library of substitute meshes with category tags: a directory of mesh files plus tags, and trimesh primitives.

Layout of a library directory: mesh files (``*.glb``, ``*.obj``, ``*.ply``, ``*.stl``) in metres, and either a
``tags.json`` mapping the file stem to ``{"name": str, "tags": [str, ...]}``, or (HOT3D layout) an
``instance.json`` mapping the file stem to ``{"instance_name": str, ...}``, whose tags come from
:data:`HOT3D_TAGS`. The default library is the three HOT3D object meshes shipped as package data in
``rwsdk_augment/data/object_library`` (Apache-2.0) plus a box, cylinder, sphere and capsule made at load time.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rwsdk.errors import FileFormatError, ValidationError

MESH_SUFFIXES = (".glb", ".gltf", ".obj", ".ply", ".stl", ".off")
DEFAULT_DIRECTORY = Path(__file__).resolve().parent / "data" / "object_library"
"""Package data (the HOT3D meshes, Apache-2.0, with LICENSE and PROVENANCE.md), so pip installs have it too."""

# Category tags of HOT3D object instances (by instance_name); names not listed get their name's words as tags.
HOT3D_TAGS: dict[str, tuple[str, ...]] = {
    "mouse": ("mouse", "electronics", "handheld", "rounded"),
    "keyboard": ("keyboard", "electronics", "flat", "elongated"),
    "cellphone": ("cellphone", "electronics", "handheld", "flat", "box_like"),
    "mug_white": ("mug", "container", "cylindrical", "handheld"),
    "coffee_pot": ("pot", "container", "cylindrical"),
    "puzzle_toy": ("toy", "handheld", "box_like"),
}


@dataclass(frozen=True, eq=False)
class LibraryEntry:
    """One substitute mesh.

    Attributes:
        name: unique name in the library (e.g. ``"mouse"``, ``"primitive_box"``).
        mesh: ``trimesh.Trimesh`` in its own frame [m].
        tags: category tags, e.g. ``("box", "primitive", "box_like")``.
        source: where it came from (a file path, or ``"trimesh.creation.<fn>"``).
    """

    name: str
    mesh: Any
    tags: tuple[str, ...]
    source: str


def primitive_entries() -> list[LibraryEntry]:
    """Box, cylinder, sphere and capsule (about 5-8 cm, metric) made with ``trimesh.creation``."""
    import trimesh

    c = trimesh.creation
    return [
        LibraryEntry(
            "primitive_box", c.box(extents=(0.05, 0.06, 0.08)), ("box", "primitive", "box_like"), "trimesh.creation.box"
        ),
        LibraryEntry(
            "primitive_cylinder",
            c.cylinder(radius=0.03, height=0.08, sections=48),
            ("cylinder", "primitive", "cylindrical", "container"),
            "trimesh.creation.cylinder",
        ),
        LibraryEntry(
            "primitive_sphere",
            c.icosphere(subdivisions=3, radius=0.035),
            ("sphere", "primitive", "rounded"),
            "trimesh.creation.icosphere",
        ),
        LibraryEntry(
            "primitive_capsule",
            c.capsule(height=0.05, radius=0.025, count=(24, 24)),
            ("capsule", "primitive", "rounded", "cylindrical"),
            "trimesh.creation.capsule",
        ),
    ]


def _read_tags(directory: Path) -> dict[str, tuple[str, tuple[str, ...]]]:
    """stem -> (name, tags) from ``tags.json`` or a HOT3D ``instance.json``."""
    for fname in ("tags.json", "instance.json"):
        path = directory / fname
        if not path.is_file():
            continue
        try:
            raw = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise FileFormatError(str(path), f"invalid JSON at line {exc.lineno}: {exc.msg}") from exc
        if not isinstance(raw, dict):
            raise FileFormatError(str(path), "top level must be an object {file stem: entry}")
        out = {}
        for stem, rec in raw.items():
            if not isinstance(rec, dict):
                raise FileFormatError(str(path), f"entry {stem!r} must be an object")
            if fname == "tags.json":
                tags = rec.get("tags")
                if not isinstance(tags, list) or not all(isinstance(t, str) for t in tags):
                    raise FileFormatError(str(path), f"entry {stem!r}: 'tags' must be a list of strings")
                out[stem] = (str(rec.get("name", stem)), tuple(tags))
            else:
                name = rec.get("instance_name")
                if not isinstance(name, str) or not name:
                    raise FileFormatError(str(path), f"entry {stem!r}: missing 'instance_name'")
                out[stem] = (name, HOT3D_TAGS.get(name, tuple(name.split("_"))))
        return out
    raise FileFormatError(str(directory), "no tags.json or instance.json next to the meshes")


def load_library(directory: str | Path | None = DEFAULT_DIRECTORY, primitives: bool = True) -> list[LibraryEntry]:
    """Entries of the mesh files in ``directory`` that have tags (plus the primitives when ``primitives``).

    ``directory=None`` gives the primitives only. A mesh file with no tags entry is skipped with a warning.

    Raises:
        FileFormatError: the directory is missing, has no tags file, or a mesh file cannot be read.
        ValidationError: the result is empty.
    """
    import warnings

    import trimesh

    entries = primitive_entries() if primitives else []
    if directory is not None:
        d = Path(directory)
        if not d.is_dir():
            raise FileFormatError(str(d), "mesh library directory not found")
        tags = _read_tags(d)
        for path in sorted(p for p in d.iterdir() if p.suffix.lower() in MESH_SUFFIXES):
            if path.stem not in tags:
                warnings.warn(f"mesh library: {path} has no tags entry; skipped", stacklevel=2)
                continue
            try:
                mesh = trimesh.load(str(path), force="mesh")
            except Exception as exc:  # trimesh raises many exception types on bad files
                raise FileFormatError(str(path), f"cannot load mesh: {exc}") from exc
            if len(getattr(mesh, "faces", ())) == 0:
                raise FileFormatError(str(path), "mesh has no faces")
            name, tag = tags[path.stem]
            entries.append(LibraryEntry(name, mesh, tag, str(path)))
    if not entries:
        raise ValidationError("object_swap.library", "at least one mesh entry", "an empty library")
    return entries
