"""Reading a robot model file for the robot template: the actuated chain, limits and mesh files it needs.

Mesh and include paths are resolved strictly: a ``package://`` URI or a relative path that leaves its
package directory (``..`` segments, absolute or symlinked escapes) is a :class:`FileFormatError`, never a
silent copy of a file outside the robot's tree.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from rwsdk.errors import FileFormatError, ValidationError

ACTUATED = ("revolute", "prismatic", "continuous")
INCLUDE_RE = re.compile(r"<xacro:include\s+filename\s*=\s*[\"']([^\"']+)[\"']")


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


def check_xacro_includes(path: Path, root: Path, depth: int = 0) -> None:
    """Every ``xacro:include`` of ``path`` (recursively, ``$(find pkg)`` excluded) stays inside ``root``.

    Raises:
        FileFormatError: an include leaves ``root`` or is missing, or includes nest deeper than 32.
    """
    if depth > 32:
        raise FileFormatError(path, "xacro includes nest deeper than 32 levels (a cycle?)")
    text = path.read_text(errors="replace")
    for m in INCLUDE_RE.finditer(text):
        target = m.group(1)
        if "$(" in target:
            continue  # resolved by xacro itself against ROS packages
        inc = (path.parent / target) if not Path(target).is_absolute() else Path(target)
        line = text[: m.start()].count("\n") + 1
        if not _inside(inc, root):
            raise FileFormatError(path, f"line {line}: xacro include {target!r} leaves the robot directory {root}")
        if not inc.is_file():
            raise FileFormatError(path, f"line {line}: xacro include {target!r} does not exist")
        check_xacro_includes(inc, root, depth + 1)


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
        return float(el.get(key, ""))
    except ValueError:
        raise FileFormatError(path, f"joint {jname!r}: limit {key}={el.get(key)!r} is not a number") from None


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


def resolve_mesh(uri: str, urdf_dir: Path, package_dirs: list[Path], path: Path) -> tuple[Path, Path]:
    """(source file, destination relative to the model folder) of one mesh URI.

    ``package://PKG/REST`` resolves as ``DIR/PKG/REST`` for the first package dir holding it and is copied to
    ``PKG/REST``; a relative path resolves against the URDF's folder. Neither may leave its package / folder.

    Raises:
        FileFormatError: an escaping, absolute, unsupported or missing mesh path.
    """
    if uri.startswith("package://"):
        rest = uri[len("package://") :]
        pkg = rest.split("/", 1)[0]
        if not pkg or pkg in (".", "..") or "/" not in rest:
            raise FileFormatError(path, f"mesh URI {uri!r}: expected package://PACKAGE/PATH")
        for d in package_dirs:
            src = d / rest
            if src.is_file():
                if not _inside(src, d / pkg):
                    raise FileFormatError(path, f"mesh URI {uri!r} leaves its package directory {d / pkg}")
                return src, Path(rest)
        if ".." in Path(rest).parts:
            raise FileFormatError(path, f"mesh URI {uri!r} leaves its package directory")
        raise FileFormatError(
            path, f"mesh URI {uri!r} not found under --package-dir {[str(d) for d in package_dirs] or 'none given'}"
        )
    if "://" in uri or Path(uri).is_absolute():
        raise FileFormatError(path, f"mesh path {uri!r}: use package://PACKAGE/PATH or a path relative to the URDF")
    src = urdf_dir / uri
    if not _inside(src, urdf_dir):
        raise FileFormatError(path, f"mesh path {uri!r} leaves the URDF's folder {urdf_dir}")
    if not src.is_file():
        raise FileFormatError(path, f"mesh path {uri!r} does not exist")
    return src, Path(uri)


def mesh_uris(robot: ET.Element) -> list[str]:
    """Distinct mesh filenames of the visual and collision geometry, in file order."""
    return list(dict.fromkeys(m.get("filename", "") for m in robot.iter("mesh") if m.get("filename")))
