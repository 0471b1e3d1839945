"""How a plugin declares what the conformance suite should check: capabilities, expected failures, samples, budgets.

A plugin object may carry a ``conformance`` attribute: a mapping, or a zero-argument method returning one::

    conformance = {
        "capabilities": ["kinematics", "model_file", "ik"],        # replaces detection when given
        "expected_failures": {"embodiment.mujoco_agreement": "MJCF and URDF differ by 1 mm at the wrist"},
        "samples": ["data/sample.csv", {"path": "data/gappy.csv", "frames": 10, "valid_frames": {"hand:right": 8}}],
        "budget": {"retarget_ms_per_frame": 20.0},
        "unavailable": "",   # a reason when the plugin cannot run here (e.g. its environment is not built)
    }

Embodiments may instead (or as well) put ``"capabilities"`` in ``info()``. Without a declaration the
capabilities are detected from the object's surface (:data:`DETECTORS`), and the report says so.
Relative sample paths resolve against the directory of the module defining the plugin's class.
Expected failures are strict: one that passes is reported as ``xpass``, a failure of the run.
"""

from __future__ import annotations

import inspect
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rwsdk.errors import ValidationError

KEYS = ("capabilities", "expected_failures", "samples", "budget", "unavailable")


def _has(obj: Any, *names: str) -> bool:
    return all(callable(getattr(obj, n, None)) for n in names)


KINEMATICS_API = ("fk", "fk_batch", "jacobian", "neutral", "self_collision")
MODEL_FILE_API = ("source_path", "source_format", "ee_frame", "tcp_offset", "base_pose", "locked_values")


def _model(p: Any) -> Any:
    """``p.model`` when the class has one whose annotation is not a RobotModel (loads it); None otherwise."""
    attr = inspect.getattr_static(type(p), "model", None)
    if attr is None:
        return None
    func = getattr(attr, "func", None) or getattr(attr, "fget", None)
    ret = getattr(func, "__annotations__", {}).get("return")
    if ret is not None and "RobotModel" in str(ret):
        return "RobotModel"
    try:
        return p.model
    except Exception:  # a model that does not load: the kinematics checks run and report why
        return "RobotModel"


def _has_model(p: Any, api: tuple[str, ...] = KINEMATICS_API) -> bool:
    """A ``model`` with the :class:`rwsdk.kinematics.RobotModel` surface (annotation, or the loaded object's API)."""
    m = _model(p)
    if m is None or m == "RobotModel":
        return m is not None
    return all(callable(getattr(m, a, None)) for a in KINEMATICS_API) and all(
        hasattr(m, a) for a in ("lower", "upper", "joint_names", *api)
    )


def _has_frame_kinematics(p: Any) -> bool:
    from rwsdk.conformance.frames import has_frame_kinematics

    return has_frame_kinematics(p)


def _mjcf(p: Any) -> bool:
    try:
        fmt = str(p.info().get("model", {}).get("format", ""))
    except Exception:  # info() problems are reported by embodiment.spec_valid
        return False
    return fmt.lower() in ("mjcf", "mujoco")


def _demo_input(p: Any) -> bool:
    try:
        params = list(inspect.signature(p.estimate).parameters.values())
    except (TypeError, ValueError):
        return False
    if not params:
        return False
    ann = params[0].annotation
    text = ann if isinstance(ann, str) else getattr(ann, "__name__", repr(ann))
    return params[0].name == "demo" or "HOIDemo" in str(text)


DETECTORS: dict[str, dict[str, Callable[[Any], bool]]] = {
    "embodiment": {
        "kinematics": _has_model,
        "model_file": lambda p: _has_model(p, MODEL_FILE_API),
        "mujoco": _mjcf,
        "ik": lambda p: _has(p, "retarget_actions"),
        "frame_kinematics": _has_frame_kinematics,
    },
    "reader": {},
    "estimator": {
        "demo_input": _demo_input,
        "sample_input": lambda p: _has(p, "estimate") and not _demo_input(p),
        "batch": lambda p: _has(p, "estimate_batch"),
    },
    "simulator": {
        "state": lambda p: _has(p, "get_state", "set_state"),
        "fk": lambda p: _has(p, "tcp_pose"),
    },
    "exporter": {},
    "augmenter": {},
}
"""Capability name -> detector, per plugin kind. The capabilities a check may require."""


@dataclass(frozen=True)
class Sample:
    """One sample input: ``path``; ``frames`` / ``valid_frames`` (track -> count) when the author states them."""

    path: Path
    frames: int | None = None
    valid_frames: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class Declaration:
    """What a plugin declared (or what was detected): see the module docstring."""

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
    except Exception as exc:  # the declaration itself is broken: report, detect instead
        problems.append(f"conformance attribute raised {type(exc).__name__}: {exc}")
        raw = {}
    unknown = sorted(set(raw) - set(KEYS))
    if unknown:
        problems.append(f"unknown conformance keys {unknown} (known: {', '.join(KEYS)})")
    caps = raw.get("capabilities")
    if caps is None and kind == "embodiment":
        try:
            caps = plugin.info().get("capabilities")
        except Exception:
            caps = None
    known = DETECTORS.get(kind, {})
    declared = caps is not None
    if caps is not None:
        caps = [str(c) for c in caps]
        bad = sorted(set(caps) - set(known))
        if bad:
            problems.append(f"unknown {kind} capabilities {bad} (known: {', '.join(sorted(known)) or 'none'})")
    else:
        caps = [name for name, detect in known.items() if detect(plugin)]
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
        tuple(caps), declared, {str(k): str(v) for k, v in xf.items()}, tuple(samples), budget, tuple(problems), unavailable
    )


def check_known(declaration: Declaration, check_ids: set[str]) -> list[str]:
    """Problems of a declaration against the known check ids (expected failures of checks that do not exist)."""
    return [f"expected failure for unknown check {c!r}" for c in sorted(set(declaration.expected_failures) - check_ids)]


def validate_kind(kind: str) -> None:
    if kind not in DETECTORS:
        raise ValidationError("conformance kind", "one of " + ", ".join(DETECTORS), repr(kind))
