"""Assembling an MJCF fragment (a ``robot.xml`` meant to be ``<include>``-d by a scene) into one flat file.

Some wheels ship a hand as fragments: defaults in one file, assets in another, the body tree in a third,
each scene including them (gymnasium-robotics' Shadow hand). Pinocchio's MJCF parser follows no
``<include>``, so the spec's ``[<side>.assemble]`` table names the pieces; a wrapper with absolute paths is
written to a cache directory, compiled by MuJoCo and saved flat (``mj_saveLastXML``) next to it. The
wheel's own files are never modified.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

from rwsdk.errors import FileFormatError, MissingDependencyError


def cache_dir() -> Path:
    """``~/.cache/rwsdk/hands`` (created on demand)."""
    d = Path.home() / ".cache" / "rwsdk" / "hands"
    d.mkdir(parents=True, exist_ok=True)
    return d


def assemble(body_file: Path, spec: dict[str, Any]) -> Path:
    """The flat MJCF of ``body_file`` (a worldbody fragment) with ``spec``'s compiler, top-level and asset includes.

    ``spec``: ``compiler`` (table of attributes; ``meshdir`` / ``texturedir`` relative to the fragment's
    directory), ``top`` and ``asset`` (file names in that directory).

    Raises:
        MissingDependencyError: MuJoCo is not installed.
        FileFormatError: a piece is missing or MuJoCo cannot compile the assembly.
    """
    try:
        import mujoco
    except ImportError as exc:
        raise MissingDependencyError(module="mujoco", extra="robotics") from exc
    root = body_file.parent
    comp = dict(spec.get("compiler", {}))
    for key in ("meshdir", "texturedir"):
        if key in comp:
            comp[key] = str((root / comp[key]).resolve())
    pieces = [root / f for f in (*spec.get("top", ()), *spec.get("asset", ()))] + [body_file]
    for p in pieces:
        if not p.is_file():
            raise FileFormatError(p, "MJCF piece named in [assemble] is not shipped")
    attrs = " ".join(f'{k}="{v}"' for k, v in comp.items())
    tops = "".join(f'<include file="{root / f}"/>' for f in spec.get("top", ()))
    assets = "".join(f'<include file="{root / f}"/>' for f in spec.get("asset", ()))
    wrapper = (
        f'<mujoco><compiler {attrs}/>{tops}<asset>{assets}</asset><worldbody><include file="{body_file}"/></worldbody></mujoco>'
    )
    key = hashlib.sha256(
        (wrapper + mujoco.__version__ + "".join(str(p.stat().st_mtime_ns) for p in pieces)).encode()
    ).hexdigest()[:16]
    out = cache_dir() / f"{body_file.stem}-{key}.xml"
    if out.is_file():
        return out
    src = cache_dir() / f"{body_file.stem}-{key}.wrapper.xml"
    src.write_text(wrapper)
    try:
        model = mujoco.MjModel.from_xml_path(str(src))
    except ValueError as exc:
        raise FileFormatError(body_file, f"MuJoCo cannot compile the assembled hand: {exc}") from None
    tmp = out.with_suffix(".tmp.xml")
    mujoco.mj_saveLastXML(str(tmp), model)
    tmp.replace(out)
    return out
