"""Building Pinocchio models (kinematic tree + collision geometry) from URDF, xacro or MJCF files.

Only imported when a :class:`~rwsdk.kinematics.model.RobotModel` is built, so ``import rwsdk`` stays
light. Mesh URIs ``package://NAME/...`` resolve against ``package_dirs`` and every ancestor
directory of the model file (so files inside a wheel's ``share`` tree resolve without setup), but the file found
must lie in ``DIR/NAME`` of a package dir or in the model's own package, the nearest ancestor named ``NAME``
(:func:`check_package_uris`; the trust model of docs/add_your_robot.md). A ``.xacro`` expands confined
(:mod:`rwsdk.kinematics.xacro_confined`).
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rwsdk.errors import FileFormatError, MissingDependencyError

URDF_SUFFIXES = (".urdf",)
XACRO_SUFFIXES = (".xacro",)
MJCF_SUFFIXES = (".xml", ".mjcf")


@dataclass(frozen=True)
class LoadedModel:
    """The full (not yet reduced) Pinocchio model of a file.

    Attributes:
        model: ``pinocchio.Model``.
        geometry: ``pinocchio.GeometryModel`` of the collision geometry, or None when the file has none
            or it could not be loaded (``geometry_error`` says why).
        source_format: ``"urdf"`` or ``"mjcf"``.
        urdf_xml: the URDF text (xacro expanded) for backends that read URDF; None for MJCF.
    """

    model: Any
    geometry: Any
    source_format: str
    urdf_xml: str | None
    geometry_error: str | None
    package_dirs: tuple[str, ...]


def _import_pinocchio() -> Any:
    try:
        import pinocchio
    except ImportError as exc:  # pragma: no cover - the robotics extra is installed in CI
        raise MissingDependencyError(module="pinocchio (pin)", extra="robotics") from exc
    return pinocchio


def search_dirs(path: Path, package_dirs: tuple[str, ...]) -> tuple[str, ...]:
    """package_dirs followed by the ancestors of ``path`` (nearest first), without duplicates."""
    dirs: list[str] = [str(Path(d)) for d in package_dirs]
    dirs += [str(p) for p in path.resolve().parents]
    return tuple(dict.fromkeys(dirs))


def expand_xacro(path: Path, package_dirs: tuple[str | os.PathLike[str], ...] = ()) -> str:
    """Expand a ``.xacro`` file to URDF text with the ``xacro`` package, confined to ``path``'s folder and
    ``package_dirs`` (:mod:`rwsdk.kinematics.xacro_confined`: no file outside them, no environment, no ``vars``)."""
    from rwsdk.kinematics.xacro_confined import expand

    return expand(path, [Path(d) for d in package_dirs])


def detect_format(path: Path) -> str:
    """``"urdf"``, ``"xacro"`` or ``"mjcf"`` from the suffix (``.urdf.xacro`` counts as xacro)."""
    name = path.name.lower()
    if name.endswith(XACRO_SUFFIXES):
        return "xacro"
    if name.endswith(URDF_SUFFIXES):
        return "urdf"
    if name.endswith(MJCF_SUFFIXES):
        return "mjcf"
    raise FileFormatError(path, "unknown robot model format: expected .urdf, .xacro, .xml or .mjcf")


def strip_geometry(urdf_xml: str) -> str:
    """URDF text without ``<visual>`` / ``<collision>`` elements (kinematics only: no mesh URIs to resolve)."""
    import xml.etree.ElementTree as ET

    root = ET.fromstring(urdf_xml)
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    return ET.tostring(root, encoding="unicode")


def check_mesh_uris(urdf_xml: str, path: Path) -> None:
    """Refuse mesh references that climb out of their package (``package://pkg/../x``).

    Raises:
        FileFormatError: naming the offending URI.
    """
    import posixpath
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(urdf_xml)
    except ET.ParseError as exc:
        raise FileFormatError(path, f"not well-formed XML: {exc}") from None
    for mesh in root.iter("mesh"):
        uri = mesh.get("filename", "")
        if uri.startswith("package://"):
            _, _, rest = uri[len("package://") :].partition("/")
            if posixpath.normpath(rest or ".").split("/")[0] == "..":
                raise FileFormatError(path, f"mesh {uri!r} climbs out of its package; refusing to read it")


def check_package_uris(urdf_xml: str, path: Path, dirs: tuple[str, ...], package_dirs: tuple[str, ...]) -> None:
    """Refuse a ``package://PKG/REST`` mesh that the search ``dirs`` (Pinocchio's order) would find outside the
    robot's packages: ``DIR/PKG`` for a given package dir, or the model file's own package (the nearest of its
    ancestors named ``PKG``), real paths. ``package://etc/hostname`` would otherwise be read from ``/etc``.

    Raises:
        FileFormatError: naming the URI and where it resolves.
    """
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(urdf_xml)
    except ET.ParseError:
        return  # reported by the parser
    own = path.resolve().parents
    for mesh in root.iter("mesh"):
        uri = mesh.get("filename", "")
        if not uri.startswith("package://"):
            continue
        pkg, _, rest = uri[len("package://") :].partition("/")
        hit = next((Path(d) / pkg / rest for d in dirs if (Path(d) / pkg / rest).is_file()), None)
        if hit is None:
            continue  # missing: Pinocchio warns and collisions are off
        given = [Path(d) / pkg for d in package_dirs if (Path(d) / pkg).resolve().is_relative_to(Path(d).resolve())]
        allowed = given + [a for a in own if a.name == pkg][:1]  # a symlinked DIR/PKG leading out is not one
        real = hit.resolve()
        if not any(real.is_relative_to(a.resolve()) for a in allowed):
            raise FileFormatError(path, f"mesh {uri!r} resolves to {real}, outside the robot's packages; refusing to read it")


def load_model(path: str | os.PathLike[str], package_dirs: tuple[str, ...] = ()) -> LoadedModel:
    """Parse a robot model file with Pinocchio (kinematics) and its collision geometry.

    Raises:
        FileFormatError: the file is missing or Pinocchio / xacro cannot parse it.
        MissingDependencyError: pinocchio (or xacro for .xacro files) is not installed.
    """
    pin = _import_pinocchio()
    path = Path(path)
    if not path.is_file():
        raise FileFormatError(path, "robot model file does not exist")
    fmt = detect_format(path)
    dirs = search_dirs(path, package_dirs)
    urdf_xml: str | None = None
    try:
        if fmt == "mjcf":
            model = pin.buildModelFromMJCF(str(path))
        else:
            urdf_xml = expand_xacro(path, package_dirs) if fmt == "xacro" else path.read_text()
            check_mesh_uris(urdf_xml, path)
            check_package_uris(urdf_xml, path, dirs, tuple(str(d) for d in package_dirs))
            model = pin.buildModelFromXML(urdf_xml)
    except FileFormatError:
        raise
    except Exception as exc:  # pinocchio raises ValueError / RuntimeError with the parser message
        raise FileFormatError(path, f"pinocchio cannot parse the model: {exc}") from exc
    geometry, geometry_error = None, None
    try:
        if fmt == "mjcf":
            geometry = pin.buildGeomFromMJCF(model, str(path), pin.COLLISION)
        else:
            geometry = pin.buildGeomFromUrdfString(model, urdf_xml, pin.COLLISION, package_dirs=list(dirs))
        if geometry.ngeoms == 0:
            geometry, geometry_error = None, "the model has no collision geometry"
    except Exception as exc:  # missing meshes: kinematics still usable, collisions reported unavailable
        geometry, geometry_error = None, f"collision geometry could not be loaded: {exc}"
        warnings.warn(
            f"{path}: {geometry_error}; self-collision checks are off for this model (pass package_dirs=)",
            UserWarning,
            stacklevel=3,
        )
    return LoadedModel(model, geometry, "mjcf" if fmt == "mjcf" else "urdf", urdf_xml, geometry_error, dirs)


def frame_name_clashes(model: Any) -> dict[str, tuple[str, ...]]:
    """Frame names Pinocchio holds more than once (a link and a joint of the same name): name -> frame types.

    ``pinocchio.buildReducedModel`` and ``getFrameId`` refuse such a model with an untyped ValueError.
    """
    from collections import Counter

    counts = Counter(f.name for f in model.frames)
    return {n: tuple(str(f.type).rsplit(".", 1)[-1] for f in model.frames if f.name == n) for n, k in counts.items() if k > 1}


def name_clash_error(path: str | os.PathLike[str], names: list[str] | tuple[str, ...]) -> FileFormatError:
    """The typed error for link / joint names shared in a model file, with the fix."""
    shown = ", ".join(repr(n) for n in names)
    fix = ", ".join(f'{n} = "{n}_link"' for n in names)
    return FileFormatError(
        Path(path),
        f"a link and a joint share the name {shown}: Pinocchio cannot tell their frames apart (it cannot reduce the model "
        f"or look the frame up); rename the link in a copy of the file (robot spec: [model] rename_links = {{ {fix} }})",
    )


def typed_frame_clash(exc: BaseException, path: str | os.PathLike[str]) -> FileFormatError | None:
    """:func:`name_clash_error` for Pinocchio's ambiguous-frame ValueError ("Several frames match the filter"), else None."""
    import re

    m = re.search(r'Several frames match the filter.*name="([^"]*)"', str(exc))
    return None if m is None else name_clash_error(path, [m.group(1)])
