"""Embodiment metadata checks: the spec (``info()``) is valid, licence and provenance are present."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from rwsdk.conformance.context import Context
from rwsdk.conformance.registry import CheckFailed, check

EMBODIMENT_KINDS = ("arm", "hand", "arm+hand", "humanoid", "mobile", "gripper")
PLACEHOLDER_MARKERS = ("RWSDK-LICENSE-PLACEHOLDER", "TODO", "FIXME", "FILL IN", "UNKNOWN")


def _is_str(v: Any) -> bool:
    return isinstance(v, str) and bool(v.strip())


def spec_problems(info: Any, name: str) -> list[str]:
    """Every problem of an embodiment's ``info()`` metadata (all of them, not the first)."""
    if not isinstance(info, dict):
        return [f"info() must return a dict, got {type(info).__name__}"]
    p: list[str] = []
    if info.get("id") != name:
        p.append(f"info()['id'] is {info.get('id')!r}, the plugin name is {name!r}")
    if info.get("kind") not in EMBODIMENT_KINDS:
        p.append(f"info()['kind'] must be one of {', '.join(EMBODIMENT_KINDS)}, got {info.get('kind')!r}")
    for key in ("name", "maker"):
        if not _is_str(info.get(key)):
            p.append(f"info()['{key}'] must be a non-empty string, got {info.get(key)!r}")
    dof = info.get("dof")
    if isinstance(dof, bool) or not isinstance(dof, int) or dof < 1:
        p.append(f"info()['dof'] must be an int >= 1, got {dof!r}")
        dof = None
    joints = info.get("joints", [])
    if not isinstance(joints, list) or not all(_is_str(j) for j in joints):
        p.append(f"info()['joints'] must be a list of joint names, got {joints!r}")
    else:
        if len(set(joints)) != len(joints):
            p.append(f"info()['joints'] has duplicates: {sorted({j for j in joints if joints.count(j) > 1})}")
        if dof is not None and joints and len(joints) != dof:
            p.append(f"info()['joints'] lists {len(joints)} joints, dof is {dof}")
    home = info.get("home")
    if home is not None:
        if not isinstance(home, list) or not all(isinstance(x, (int, float)) and math.isfinite(x) for x in home):
            p.append(f"info()['home'] must be a list of finite numbers, got {home!r}")
        elif dof is not None and len(home) != dof:
            p.append(f"info()['home'] has {len(home)} values, dof is {dof}")
    tags = info.get("tags")
    if not isinstance(tags, list) or not all(_is_str(t) for t in tags):
        p.append(f"info()['tags'] must be a list of non-empty strings, got {tags!r}")
    spec = info.get("spec")
    if spec is not None and str(spec).endswith(".toml"):
        p += _toml_problems(Path(str(spec)))
    return p


def _toml_problems(path: Path) -> list[str]:
    import tomllib

    if not path.is_file():
        return [f"{path}: spec file named by info()['spec'] does not exist"]
    try:
        tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        return [f"{path}: invalid TOML: {exc}"]
    return []


def _fresh_info(ctx: Context) -> Any:
    """info() of a fresh instance from the entry point: the metadata ``rwsdk plugins`` lists, before any model loads."""
    if ctx.factory is None:
        return ctx.plugin.info()
    if "fresh_info" not in ctx.cache:
        made = ctx.factory.load()
        ctx.cache["fresh_info"] = (made() if callable(made) else made).info()
    return ctx.cache["fresh_info"]


@check("embodiment.spec_valid", "embodiment")
def spec_valid(ctx: Context) -> str:
    """info() is a valid spec: id = name, kind, name, maker, dof, tags; joints (when listed) distinct and dof many;
    home (when given) dof finite values; the spec file parses (every problem reported at once)."""
    info = _fresh_info(ctx)
    problems = spec_problems(info, ctx.name)
    if problems:
        raise CheckFailed(f"{len(problems)} problem(s): " + "; ".join(problems), problems=problems)
    return f"{info['kind']}, {info['dof']} dof, {len(info['tags'])} tags"


def licence_problems(info: dict[str, Any]) -> list[str]:
    """Every missing licence / provenance item of an embodiment's metadata and robot directory."""
    p: list[str] = []
    lic = info.get("licence") or info.get("license")
    if not _is_str(lic) or any(m.lower() in str(lic).lower() for m in PLACEHOLDER_MARKERS):
        p.append(f"info()['licence'] must name the licence (SPDX id), got {lic!r}")
    maker = info.get("maker")
    if _is_str(maker) and any(m.lower() in str(maker).lower() for m in PLACEHOLDER_MARKERS):
        p.append(f"info()['maker'] is a placeholder: {maker!r}")
    model = info.get("model")
    if not isinstance(model, dict):
        p.append("info()['model'] must describe the model source (upstream, licence)")
    else:
        for key, what in (("upstream", "say where the model file comes from"), ("licence", "name the model file's licence")):
            v = model.get(key) or model.get({"upstream": "source", "licence": "license"}[key])
            if not _is_str(v) or any(m.lower() in str(v).lower() for m in PLACEHOLDER_MARKERS):
                p.append(f"info()['model']['{key}'] must {what}, got {v!r}")
    spec = info.get("spec")
    if spec is not None:
        d = Path(str(spec)).parent
        lic_file = d / "LICENSE"
        if not lic_file.is_file():
            p.append(f"{lic_file}: missing")
        else:
            text = lic_file.read_text(errors="replace")
            if len(text.strip()) < 20 or "RWSDK-LICENSE-PLACEHOLDER" in text:
                p.append(f"{lic_file}: still the placeholder (or empty): put the licence text there")
        if not (d / "README.md").is_file():
            p.append(f"{d / 'README.md'}: missing (provenance of the model and the spec values)")
    return p


@check("embodiment.licence_provenance", "embodiment")
def licence_provenance(ctx: Context) -> str:
    """Licence (SPDX) of the plugin and of its model file, model upstream, a LICENSE text and a README next to the spec."""
    info = ctx.plugin.info()
    if not isinstance(info, dict):
        raise CheckFailed("info() is not a dict")
    problems = licence_problems(info)
    if problems:
        raise CheckFailed("; ".join(problems), problems=problems)
    return f"licence {info.get('licence') or info.get('license')}, model licence {info['model'].get('licence')}"
