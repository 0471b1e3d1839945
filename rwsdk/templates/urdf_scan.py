"""Reading a robot model file for the robot template: the actuated chain, limits and mesh files it needs.

Mesh paths are resolved strictly (the trust model of docs/add_your_robot.md): a ``package://`` URI resolves
only inside a ``--package-dir`` or the URDF's own package folder, a relative path only inside the URDF's folder;
``..`` segments, absolute paths, symlinked escapes and non-regular files are a :class:`FileFormatError`, never
a silent copy of a file outside the robot's tree. xacro includes are confined where xacro opens them
(:mod:`rwsdk.kinematics.xacro_confined`).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from rwsdk.errors import FileFormatError, ValidationError

ACTUATED = ("revolute", "prismatic", "continuous")


@dataclass(frozen=True)
class Joint:
    """One URDF joint: name, type, parent / child link, limits [rad or m] (None for continuous / fixed)."""

    name: str
    type: str
    parent: str
    child: str
    lower: float | None
    upper: float | None


@dataclass(frozen=True)
class Chain:
    """The actuated chain of a URDF from the root link to ``ee_link``."""

    robot_name: str
    root: str
    ee_link: str
    joints: tuple[Joint, ...]


def _inside(path: Path, root: Path) -> bool:
    try:
        path.resolve().relative_to(root.resolve())
    except ValueError:
        return False
    return True


def parse_urdf(text: str, path: Path) -> ET.Element:
    """The ``<robot>`` element of URDF ``text``.

    Raises:
        FileFormatError: not XML or not a URDF robot.
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise FileFormatError(path, f"not valid XML: {exc}") from None
    if root.tag != "robot":
        raise FileFormatError(path, f"root element is <{root.tag}>, expected <robot>")
    return root


def _float(el: ET.Element | None, key: str, path: Path, jname: str) -> float | None:
    if el is None or el.get(key) is None:
        return None
    try:
        value = float(el.get(key, ""))
    except ValueError:
        raise FileFormatError(path, f"joint {jname!r}: limit {key}={el.get(key)!r} is not a number") from None
    if not math.isfinite(value):
        raise FileFormatError(path, f"joint {jname!r}: limit {key}={el.get(key)!r} is not finite")
    return value


def joints_of(robot: ET.Element, path: Path) -> list[Joint]:
    out = []
    for j in robot.findall("joint"):
        name, jtype = j.get("name"), j.get("type")
        parent, child = j.find("parent"), j.find("child")
        if not name or not jtype or parent is None or child is None:
            raise FileFormatError(path, f"joint {name!r}: needs name, type, <parent link> and <child link>")
        lim = j.find("limit")
        out.append(
            Joint(
                name,
                jtype,
                parent.get("link", ""),
                child.get("link", ""),
                _float(lim, "lower", path, name),
                _float(lim, "upper", path, name),
            )
        )
    return out


def actuated_chain(robot: ET.Element, path: Path, ee_link: str | None = None) -> Chain:
    """The chain from the root link to ``ee_link`` (default: the leaf link below the most actuated joints).

    Raises:
        FileFormatError: no actuated joint, several roots, or ``ee_link`` is not a link.
    """
    joints = joints_of(robot, path)
    links = [lk.get("name", "") for lk in robot.findall("link")]
    by_child = {j.child: j for j in joints}
    roots = [lk for lk in links if lk not in by_child]
    if len(roots) != 1:
        raise FileFormatError(path, f"expected one root link, found {roots}")

    def up(link: str) -> list[Joint]:
        chain, seen = [], set()
        while link in by_child:
            if link in seen:
                raise FileFormatError(path, f"the joint tree has a cycle at link {link!r}")
            seen.add(link)
            chain.append(by_child[link])
            link = by_child[link].parent
        return chain[::-1]

    if ee_link is None:
        leaves = [lk for lk in links if lk not in {j.parent for j in joints}]
        ee_link = max(leaves, key=lambda lk: sum(j.type in ACTUATED for j in up(lk)))
    elif ee_link not in links:
        raise ValidationError("--ee-frame", f"a link of {path.name} ({', '.join(links[:30])})", repr(ee_link))
    chain = tuple(j for j in up(ee_link) if j.type in ACTUATED)
    if not chain:
        raise FileFormatError(path, f"no actuated joint between the root {roots[0]!r} and {ee_link!r}")
    return Chain(robot.get("name", path.stem), roots[0], ee_link, chain)


def package_roots(pkg: str, urdf_dir: Path, package_dirs: list[Path]) -> list[Path]:
    """The folders ``package://PKG/...`` may resolve to: ``DIR/PKG`` for each ``--package-dir`` DIR whose real path
    stays inside DIR (a symlinked package leading out of it is not one), then the URDF's own package: the nearest
    of its folders or their ancestors named ``PKG`` (the ROS layout, ``PKG/urdf/robot.urdf``). Never any other
    ancestor: ``package://etc/hostname`` does not reach ``/etc``."""
    roots = [d / pkg for d in package_dirs if (d / pkg).is_dir() and _inside(d / pkg, d)]
    return roots + [a for a in (urdf_dir, *urdf_dir.parents) if a.name == pkg][:1]


def _regular_inside(src: Path, root: Path) -> bool:
    return _inside(src, root) and src.is_file()


def resolve_mesh(uri: str, urdf_dir: Path, package_dirs: list[Path], path: Path) -> tuple[Path, Path]:
    """(source file, destination relative to the model folder) of one mesh URI.

    ``package://PKG/REST`` resolves as ``ROOT/REST`` for the first of :func:`package_roots` holding it and is
    copied to ``PKG/REST``; a relative path resolves against the URDF's folder and is copied to the same relative
    path. ``..`` segments are refused outright (with a symlinked folder they can climb anywhere, and the copy would
    climb out of the destination); the source's real path (symlinks resolved) must stay inside its package /
    folder and be a regular file.

    Raises:
        FileFormatError: an escaping, absolute, unsupported or missing mesh path.
    """
    if "\x00" in uri:
        raise FileFormatError(path, f"mesh path {uri!r} holds a NUL byte")
    if uri.startswith("package://"):
        rest = uri[len("package://") :]
        pkg, _, sub = rest.partition("/")
        if not pkg or pkg in (".", "..") or not sub:
            raise FileFormatError(path, f"mesh URI {uri!r}: expected package://PACKAGE/PATH")
        if ".." in sub.split("/") or sub.startswith("/"):
            raise FileFormatError(path, f"mesh URI {uri!r} leaves its package directory (.. or an absolute path)")
        roots = package_roots(pkg, urdf_dir, package_dirs)
        for root in roots:
            if _regular_inside(root / sub, root):
                return root / sub, Path(pkg, sub)
            if (root / sub).exists():
                raise FileFormatError(path, f"mesh URI {uri!r} is not a regular file inside its package {root}")
        where = [str(r) for r in roots] or f"no folder named {pkg!r} (pass --package-dir DIR holding {pkg}/)"
        raise FileFormatError(path, f"mesh URI {uri!r} not found in {where}")
    if "://" in uri or Path(uri).is_absolute():
        raise FileFormatError(path, f"mesh path {uri!r}: use package://PACKAGE/PATH or a path relative to the URDF")
    if ".." in uri.split("/"):
        raise FileFormatError(path, f"mesh path {uri!r} leaves the URDF's folder {urdf_dir} (..)")
    src = urdf_dir / uri
    if not _inside(src, urdf_dir):
        raise FileFormatError(path, f"mesh path {uri!r} leaves the URDF's folder {urdf_dir} (a symlink)")
    if not src.is_file():
        raise FileFormatError(path, f"mesh path {uri!r} does not exist or is not a regular file")
    return src, Path(uri)


def mesh_uris(robot: ET.Element) -> list[str]:
    """Distinct mesh filenames of the visual and collision geometry, in file order."""
    return list(dict.fromkeys(m.get("filename", "") for m in robot.iter("mesh") if m.get("filename")))
