"""Reading an MJCF hand for the hand template, confined to its folder: the files it names, and its compiled tree.

The MJCF is untrusted (docs/add_your_robot.md, "Trust model"). Before MuJoCo sees it, every ``file`` attribute
(meshes, textures, height fields, skins) is resolved against the compiler's ``assetdir`` / ``meshdir`` /
``texturedir`` and the file's own folder and must stay inside that folder (no absolute path, no ``..``, no symlink
leading out, a regular file); ``<include>`` is refused (flatten the model first, e.g. MuJoCo's ``mj_saveLastXML``).
MuJoCo then compiles a copy staged in a temporary folder holding only those files, never the original tree. The
wheel that ships the model (robosuite, robosuite-models) is never imported.
"""

from __future__ import annotations

import shutil
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

from rwsdk.errors import FileFormatError, MissingDependencyError
from rwsdk.templates.hand_tree import HandTree, from_mjmodel

MAX_BYTES = 64 * 2**20
"""MJCF files larger than this are refused before parsing (a hand's MJCF is a few tens of KB)."""
_DIR_OF = {"mesh": "meshdir", "skin": "meshdir", "hfield": "meshdir", "texture": "texturedir"}


def _inside(p: Path, root: Path) -> bool:
    try:
        p.resolve().relative_to(root.resolve())
    except ValueError:
        return False
    return True


def _rel(value: str, what: str, path: Path) -> Path:
    if "\x00" in value or Path(value).is_absolute() or "://" in value:
        raise FileFormatError(path, f"{what} {value!r}: use a path relative to the MJCF's folder")
    if ".." in Path(value).parts:
        raise FileFormatError(path, f"{what} {value!r} leaves the MJCF's folder (..)")
    return Path(value)


def read_mjcf(path: Path) -> tuple[str, ET.Element, list[tuple[Path, Path]]]:
    """(text, ``<mujoco>`` element, [(source file, destination relative to the MJCF's folder)]) of the MJCF ``path``.

    Raises:
        FileFormatError: not a regular file, too large, not XML / not ``<mujoco>``, an ``<include>``, or a named file
            that is missing or escapes the MJCF's folder.
    """
    if not path.is_file():
        raise FileFormatError(path, "robot model file does not exist or is not a regular file")
    if path.stat().st_size > MAX_BYTES:
        raise FileFormatError(path, f"MJCF larger than {MAX_BYTES} bytes")
    try:
        text = path.read_text()
        root = ET.fromstring(text)
    except UnicodeDecodeError as exc:
        raise FileFormatError(path, f"not UTF-8 text: {exc}") from None
    except ET.ParseError as exc:
        raise FileFormatError(path, f"not valid XML: {exc}") from None
    if root.tag != "mujoco":
        raise FileFormatError(path, f"root element is <{root.tag}>, expected <mujoco> (an MJCF)")
    if root.find(".//include") is not None:
        raise FileFormatError(path, "MJCF <include> is not supported by the template: flatten the model first (mj_saveLastXML)")
    dirs = {"assetdir": Path(), "meshdir": Path(), "texturedir": Path()}
    for comp in root.iter("compiler"):
        for key in ("assetdir", "meshdir", "texturedir"):
            if comp.get(key) is not None:
                dirs[key] = _rel(comp.get(key, ""), f"<compiler {key}>", path)
        if comp.get("assetdir") is not None:
            dirs["meshdir"] = dirs["meshdir"] if comp.get("meshdir") else dirs["assetdir"]
            dirs["texturedir"] = dirs["texturedir"] if comp.get("texturedir") else dirs["assetdir"]
    folder = path.parent
    files: dict[Path, Path] = {}
    for el in root.iter():
        value = el.get("file")
        if value is None:
            continue
        rel = dirs[_DIR_OF.get(el.tag, "assetdir")] / _rel(value, f"<{el.tag} file>", path)
        src = folder / rel
        if not _inside(src, folder):
            raise FileFormatError(path, f"<{el.tag} file={value!r}> leaves the MJCF's folder {folder} (a symlink)")
        if not src.is_file():
            raise FileFormatError(path, f"<{el.tag} file={value!r}> does not exist or is not a regular file ({rel})")
        files[rel] = src
    return text, root, [(src, rel) for rel, src in files.items()]


def compile_tree(path: Path, text: str, files: list[tuple[Path, Path]]) -> HandTree:
    """The :class:`HandTree` of the MJCF ``text`` (read from ``path``), compiled by MuJoCo from a staged copy.

    Raises:
        MissingDependencyError: MuJoCo is not installed (``rwsdk[robotics]``).
        FileFormatError: MuJoCo cannot compile it, or a joint the generic hand cannot drive.
    """
    try:
        import mujoco
    except ImportError as exc:
        raise MissingDependencyError(module="mujoco", extra="robotics") from exc
    with tempfile.TemporaryDirectory(prefix="rwsdk-mjcf-") as tmp:
        stage = Path(tmp)
        for src, rel in files:
            (stage / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, stage / rel)
        (stage / path.name).write_text(text)
        try:
            model = mujoco.MjModel.from_xml_path(str(stage / path.name))
        except ValueError as exc:
            raise FileFormatError(path, f"MuJoCo cannot compile the MJCF: {exc}") from None
    name = ET.fromstring(text).get("model") or path.stem
    return from_mjmodel(model, path, name)
