"""Robot templates: ``rwsdk new embodiment NAME --urdf PATH`` writes a ready plugin distribution.

The output is a normal distribution (pyproject with the entry point, ``robots/<name>/spec.toml``, the model file
and its meshes, README, LICENSE placeholder, tests calling the conformance suite). It is written to a
temporary folder next to the destination and renamed into place only when complete: a failed run leaves
nothing behind.
"""

from __future__ import annotations

import re
import shutil
import string
import tempfile
from collections.abc import Sequence
from importlib.resources import files
from pathlib import Path

from rwsdk.embodiments.robot_dir import PLACEHOLDER
from rwsdk.errors import FileFormatError, ValidationError
from rwsdk.templates.hand_scan import scan_hand
from rwsdk.templates.urdf_scan import Chain, actuated_chain, check_xacro_includes, mesh_uris, parse_urdf, resolve_mesh

KINDS = ("arm", "hand", "humanoid")
NAME_RE = re.compile(r"^[a-z][a-z0-9_]{1,40}$")


def _render(template: str, values: dict[str, str], kind: str = "arm") -> str:
    own = files("rwsdk.templates") / f"embodiment_{kind}" / template
    text = (own if own.is_file() else files("rwsdk.templates") / "common" / template).read_text()
    return string.Template(text).substitute(values)


def _model_text(urdf: Path, package_dirs: list[Path]) -> str:
    if not urdf.is_file():
        raise FileFormatError(urdf, "robot model file does not exist")
    if urdf.name.endswith(".xacro"):
        from rwsdk.kinematics.loading import expand_xacro

        check_xacro_includes(urdf, package_dirs[0] if package_dirs else urdf.parent)
        return expand_xacro(urdf)
    if not urdf.name.endswith(".urdf"):
        raise FileFormatError(urdf, "expected a .urdf or .xacro file (MJCF robots: write the spec by hand, see docs)")
    try:
        return urdf.read_text()
    except UnicodeDecodeError as exc:
        raise FileFormatError(urdf, f"not UTF-8 text: {exc}") from None


def _rename_clashing_links(text: str, path: Path) -> tuple[str, dict[str, str]]:
    """Rename links that share their name with a joint (Pinocchio cannot tell their frames apart): ``x`` -> ``x_link``."""
    import xml.etree.ElementTree as ET

    robot = parse_urdf(text, path)
    joints = {j.get("name") for j in robot.iter("joint")}
    renames = {lk.get("name", ""): lk.get("name", "") + "_link" for lk in robot.findall("link") if lk.get("name") in joints}
    if not renames:
        return text, {}
    for lk in robot.findall("link"):
        if lk.get("name") in renames:
            lk.set("name", renames[lk.get("name", "")])
    for j in robot.findall("joint"):
        for tag in ("parent", "child"):
            el = j.find(tag)
            if el is not None and el.get("link") in renames:
                el.set("link", renames[el.get("link", "")])
    return ET.tostring(robot, encoding="unicode"), renames


def _values(name: str, urdf: Path, chain: Chain, mesh_count: int, meta: dict[str, str]) -> dict[str, str]:
    home, cont = [], []
    for j in chain.joints:
        if j.type == "continuous" or j.lower is None or j.upper is None:
            cont.append(j.name)
            home.append(0.0)
        else:
            home.append(0.5 * (j.lower + j.upper))
    model_name = urdf.name[: -len(".xacro")] if urdf.name.endswith(".xacro") else urdf.name
    model_name = model_name if model_name.endswith(".urdf") else model_name + ".urdf"
    package = f"rwsdk_{name}"
    return {
        "name": name,
        "embodiment_name": name,
        "entry_point": f'{name} = "{package}:{name}"',  # hands: <id>-<side> (rwsdk.templates.hand)
        "dist": f"rwsdk-{name.replace('_', '-')}",
        "package": package,
        "robot_title": meta.get("title") or chain.robot_name,
        "maker": meta.get("maker") or PLACEHOLDER,
        "licence": meta.get("licence") or PLACEHOLDER,
        "model_licence": meta.get("model_licence") or PLACEHOLDER,
        "upstream": meta.get("upstream") or PLACEHOLDER,
        "urdf_name": model_name,
        "urdf_source": str(urdf),
        "mesh_count": str(mesh_count),
        "dof": str(len(chain.joints)),
        "ee_frame": chain.ee_link,
        "joints": ", ".join(f'"{j.name}"' for j in chain.joints),
        "joint_list": ", ".join(f"`{j.name}`" for j in chain.joints),
        "home": ", ".join(f"{h:.6g}" for h in home),
        "continuous_line": f"continuous_joints = [{', '.join(repr(c) for c in cont)}]\n".replace("'", '"') if cont else "",
    }


def new_embodiment(
    name: str,
    urdf: str | Path,
    out: str | Path = ".",
    *,
    kind: str = "arm",
    ee_frame: str | None = None,
    package_dirs: Sequence[str | Path] = (),
    meta: dict[str, str] | None = None,
    side: str = "right",
    fingertips: Sequence[str] | None = None,
) -> Path:
    """Write the plugin distribution ``out/rwsdk-<name>`` for the robot in ``urdf`` and return its folder.

    Args:
        name: entry-point name (lower case, digits, ``_``).
        urdf: a .urdf or .xacro file; its meshes are copied into the package.
        out: parent folder of the new distribution.
        kind: ``"arm"``, ``"hand"`` (a hand spec of one hand side) or ``"humanoid"`` (a humanoid
            spec whose body map is detected from the joint tree, see :mod:`rwsdk.templates.humanoid_scan`).
        ee_frame: arm: the link the TCP hangs on (default: the deepest link of the actuated chain).
        package_dirs: folders resolving ``package://`` mesh URIs (the URDF's ancestors are searched too).
        meta: optional ``maker``, ``licence``, ``model_licence``, ``upstream``, ``title`` (else placeholders).
        side: hand: ``"right"`` or ``"left"``, the side the URDF models.
        fingertips: hand: fingertip links in the order thumb, index, middle, ring, pinky (default: detected leaves).

    Raises:
        ValidationError: bad name / kind / ee_frame, or the destination exists.
        FileFormatError: the model file or a mesh / include is missing, malformed or escapes its package; humanoid:
            a joint the generic humanoid cannot drive or a root frame that is not x forward / y left.
    """
    if not NAME_RE.match(name):
        raise ValidationError(
            "rwsdk new embodiment NAME", "lower case letters, digits and _ (2-41 chars, a letter first)", repr(name)
        )
    if kind not in KINDS:
        raise ValidationError("--kind", f"one of {', '.join(KINDS)}", repr(kind))
    if kind == "hand" and side not in ("right", "left"):
        raise ValidationError("--side", "right or left (the hand side the URDF models)", repr(side))
    if kind != "hand" and (fingertips is not None or side != "right"):
        raise ValidationError("--fingertips / --side", "only with --kind hand", repr(kind))
    if kind == "hand" and ee_frame is not None:
        raise ValidationError("--ee-frame", "only with --kind arm (hands declare fingertips: --fingertips)", repr(ee_frame))
    if kind == "humanoid" and ee_frame is not None:
        raise ValidationError("--ee-frame", "only with --kind arm (a humanoid's body map is in spec.toml)", repr(ee_frame))
    urdf = Path(urdf).resolve()
    dirs = [Path(d).resolve() for d in package_dirs]
    text, renames = _rename_clashing_links(_model_text(urdf, dirs), urdf)
    robot = parse_urdf(text, urdf)
    if kind == "hand":
        tips = [renames.get(t, t) for t in fingertips] if fingertips is not None else None
        scan = scan_hand(robot, urdf, tips)
    chain = actuated_chain(robot, urdf, ee_frame if kind == "arm" else None)
    search = dirs + list(urdf.parent.parents) + [urdf.parent]
    uris = mesh_uris(robot)
    meshes = [resolve_mesh(u, urdf.parent, search, urdf) for u in uris]
    values = _values(name, urdf, chain, len(meshes), meta or {})
    values["renames"] = ", ".join(f"`{a}` -> `{b}`" for a, b in renames.items()) or "none"
    if kind == "hand":
        from rwsdk.templates.hand import hand_values

        values = hand_values(scan, side, values)
    if kind == "humanoid":
        from rwsdk.templates.humanoid import humanoid_values
        from rwsdk.templates.humanoid_scan import scan_humanoid

        sources = dict(zip(uris, (src for src, _ in meshes), strict=True))
        values = humanoid_values(scan_humanoid(robot, urdf, sources.__getitem__), values)
    dest = Path(out).resolve() / values["dist"]
    if dest.exists():
        raise ValidationError("rwsdk new embodiment --out", f"a folder without {dest.name}", f"{dest} exists")
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}-", dir=dest.parent))
    try:
        pkg = tmp / values["package"]
        robot_dir = pkg / "robots" / name
        model = robot_dir / "model"
        model.mkdir(parents=True)
        (model / values["urdf_name"]).write_text(text)
        for src, rel in meshes:
            (model / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, model / rel)
        writes = {
            "pyproject.toml": "pyproject.toml.tmpl",
            "README.md": "README.md.tmpl",
            f"{values['package']}/__init__.py": "package_init.py.tmpl",
            f"{values['package']}/robots/{name}/spec.toml": "spec.toml.tmpl",
            f"{values['package']}/robots/{name}/README.md": "robot_README.md.tmpl",
            f"{values['package']}/robots/{name}/LICENSE": "LICENSE.tmpl",
            f"tests/test_{name}_conformance.py": "test_conformance.py.tmpl",
        }
        for rel_name, tmpl in writes.items():
            (tmp / rel_name).parent.mkdir(parents=True, exist_ok=True)
            (tmp / rel_name).write_text(_render(tmpl, values, kind))
        tmp.rename(dest)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return dest
