"""Renaming URDF links whose name collides with a joint's (Pinocchio cannot reduce such a model).

Pinocchio names a body frame after its link and a joint frame after its joint; when both share a name
(SO-100: link ``gripper`` and joint ``gripper``) ``pinocchio.buildReducedModel`` fails on the ambiguous
frame. A spec lists ``[model] rename_links = { old = "new" }``; the renamed copy is written once to a
cache directory keyed by the source file's content hash. Geometry, joints and mesh URIs are untouched.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from pathlib import Path

from rwsdk.errors import FileFormatError


def cache_dir() -> Path:
    """Where patched model copies go: ``rwsdk-arms`` in the temp directory (:func:`tempfile.gettempdir`)."""
    return Path(tempfile.gettempdir()) / "rwsdk-arms"


def rename_links(path: Path, renames: Mapping[str, str]) -> Path:
    """A copy of URDF ``path`` with links renamed per ``renames`` (``old -> new``), in :func:`cache_dir`.

    Raises:
        FileFormatError: the file is not valid XML, a link to rename is missing, or a new name is taken.
    """
    data = path.read_bytes()
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise FileFormatError(path, f"not valid XML: {exc}") from None
    links = {el.get("name") for el in root.iter("link")}
    for old, new in renames.items():
        if old not in links:
            raise FileFormatError(path, f"rename_links: no link named {old!r}")
        if new in links:
            raise FileFormatError(path, f"rename_links: the new name {new!r} is already a link")
    for el in root.iter("link"):
        el.set("name", renames.get(el.get("name", ""), el.get("name", "")))
    for tag in ("parent", "child"):
        for el in root.iter(tag):
            if el.get("link") in renames:
                el.set("link", renames[el.get("link", "")])
    key = hashlib.sha256(data + repr(sorted(renames.items())).encode()).hexdigest()[:16]
    out = cache_dir() / key / path.name
    if not out.is_file():
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_suffix(out.suffix + f".{os.getpid()}.tmp")
        tmp.write_bytes(ET.tostring(root, encoding="utf-8", xml_declaration=True))
        os.replace(tmp, out)  # atomic: concurrent loaders never see a half-written file
    return out
