"""How a plugin declares what the conformance suite should check: capabilities, expected failures, samples, budgets.

Capabilities are the plugin's own declaration, its ``capabilities`` class attribute (names of
:data:`rwsdk.plugins.protocols.CAPABILITIES`, verified by the registry at load; an embodiment lists them in
``info()["capabilities"]`` too). Nothing is detected from the object's surface. One capability follows from
declared data: an embodiment whose ``info()["model"]["format"]`` is MJCF has ``mujoco``.

Everything else goes in an optional ``conformance`` attribute: a mapping, or a zero-argument method returning one::

    conformance = {
        "expected_failures": {"embodiment.mujoco_agreement": "MJCF and URDF differ by 1 mm at the wrist"},
        "samples": ["data/sample.csv", {"path": "data/gappy.csv", "frames": 10, "valid_frames": {"hand:right": 8}}],
        "budget": {"retarget_ms_per_frame": 20.0},
        "unavailable": "",   # a reason when the plugin cannot run here (e.g. its environment is not built)
    }

Relative sample paths resolve against the directory of the module defining the plugin's class.
Expected failures are strict: one that passes is reported as ``xpass``, a failure of the run.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rwsdk.errors import ValidationError
from rwsdk.plugins.capabilities import capabilities_of
from rwsdk.plugins.protocols import CAPABILITIES

KEYS = ("expected_failures", "samples", "budget", "unavailable")

DERIVED: dict[str, tuple[str, ...]] = {"embodiment": ("mujoco",)}
"""Capabilities that follow from declared data rather than from the ``capabilities`` attribute."""

KNOWN_CAPABILITIES: dict[str, frozenset[str]] = {
    kind: frozenset(table) | frozenset(DERIVED.get(kind, ())) for kind, table in CAPABILITIES.items()
}
"""Kind -> every capability a check may require."""


def _mjcf(plugin: Any) -> bool:
    """``mujoco``: the embodiment's declared model format is MJCF."""
    try:
        fmt = str(plugin.info().get("model", {}).get("format", ""))
    except Exception:  # info() problems are reported by embodiment.spec_valid
        return False
    return fmt.lower() in ("mjcf", "mujoco")


def _capabilities(plugin: Any, kind: str, problems: list[str]) -> list[str]:
    """Declared capabilities (+ the derived ones), sorted; a malformed or unknown one is listed in ``problems``."""
    try:
        caps = set(capabilities_of(plugin))
    except ValidationError as exc:
        problems.append(str(exc))
        caps = set()
    bad = sorted(caps - KNOWN_CAPABILITIES.get(kind, frozenset()))
    if bad:
        known = ", ".join(sorted(CAPABILITIES.get(kind, {}))) or "none"
        problems.append(f"unknown {kind} capabilities {bad} (known: {known})")
    if kind == "embodiment":
        try:
            listed = plugin.info().get("capabilities")
        except Exception:  # reported by embodiment.spec_valid
            listed = None
        if listed is not None and sorted(map(str, listed)) != sorted(caps):
            problems.append(f"info()['capabilities'] {sorted(listed)} differs from the capabilities attribute {sorted(caps)}")
        if _mjcf(plugin):
            caps.add("mujoco")
    return sorted(caps)


@dataclass(frozen=True)
class Sample:
    """One sample input: ``path``; ``frames`` / ``valid_frames`` (track -> count) when the author states them."""

    path: Path
    frames: int | None = None
    valid_frames: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class Declaration:
    """What a plugin declared: see the module docstring (``declared`` is always True: nothing is detected)."""

    capabilities: tuple[str, ...]
    declared: bool
    expected_failures: dict[str, str]
    samples: tuple[Sample, ...]
    budget: dict[str, float]
    problems: tuple[str, ...]
    unavailable: str = ""


def _raw(plugin: Any) -> Mapping[str, Any]:
    raw = getattr(plugin, "conformance", None)
    if callable(raw):
        raw = raw()
    return {} if raw is None else raw


def _base_dir(plugin: Any) -> Path:
    mod = sys.modules.get(type(plugin).__module__)
    f = getattr(mod, "__file__", None)
    return Path(f).parent if f else Path.cwd()


def _sample(item: Any, base: Path, problems: list[str]) -> Sample | None:
    """One sample entry (a path or a table); relative paths resolve against ``base``."""
    if isinstance(item, (str, Path)):
        item = {"path": item}
    if not isinstance(item, Mapping) or "path" not in item:
        problems.append(f"samples: each entry must be a path or a table with 'path', got {item!r}")
        return None
    p = Path(item["path"])
    p = p if p.is_absolute() else base / p
    frames = item.get("frames")
    valid = dict(item.get("valid_frames", {}))
    if frames is not None and (not isinstance(frames, int) or frames < 0):
        problems.append(f"samples[{p.name}].frames must be an int >= 0, got {frames!r}")
        frames = None
    return Sample(p, frames, {str(k): int(v) for k, v in valid.items()})


def read_declaration(plugin: Any, kind: str, extra_samples: tuple[Any, ...] = ()) -> Declaration:
    """The plugin's :class:`Declaration`; malformed parts are listed in ``problems`` (never raised)."""
    problems: list[str] = []
    try:
        raw = dict(_raw(plugin))
    except Exception as exc:  # the declaration itself is broken: report it
        problems.append(f"conformance attribute raised {type(exc).__name__}: {exc}")
        raw = {}
    unknown = sorted(set(raw) - set(KEYS))
    if unknown:
        problems.append(f"unknown conformance keys {unknown} (known: {', '.join(KEYS)})")
    if "capabilities" in raw:
        problems.append(
            "capabilities are declared in the plugin's capabilities attribute (rwsdk.plugins.protocols.CAPABILITIES), "
            "not in its conformance declaration"
        )
    caps = _capabilities(plugin, kind, problems)
    xf = raw.get("expected_failures", {})
    if not isinstance(xf, Mapping):
        problems.append(f"expected_failures must be a table of check id -> reason, got {type(xf).__name__}")
        xf = {}
    base = _base_dir(plugin)
    items = [(i, base) for i in raw.get("samples", ())] + [(i, Path.cwd()) for i in extra_samples]
    samples = [s for s in (_sample(i, b, problems) for i, b in items) if s is not None]
    budget_raw = raw.get("budget", {})
    budget: dict[str, float] = {}
    for k, v in dict(budget_raw).items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or v <= 0:
            problems.append(f"budget.{k} must be a number > 0, got {v!r}")
        else:
            budget[str(k)] = float(v)
    unavailable = raw.get("unavailable") or ""
    if not isinstance(unavailable, str):
        problems.append(f"unavailable must be a reason (str), got {type(unavailable).__name__}")
        unavailable = ""
    return Declaration(
        tuple(caps), True, {str(k): str(v) for k, v in xf.items()}, tuple(samples), budget, tuple(problems), unavailable
    )


def check_known(declaration: Declaration, check_ids: set[str]) -> list[str]:
    """Problems of a declaration against the known check ids (expected failures of checks that do not exist)."""
    return [f"expected failure for unknown check {c!r}" for c in sorted(set(declaration.expected_failures) - check_ids)]


def validate_kind(kind: str) -> None:
    if kind not in KNOWN_CAPABILITIES:
        raise ValidationError("conformance kind", "one of " + ", ".join(KNOWN_CAPABILITIES), repr(kind))
