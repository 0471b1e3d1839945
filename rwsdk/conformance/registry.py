"""The check registry: plain functions with stable ids, grouped by plugin kind, gated by capabilities."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

CHECK_MODULES = (
    "rwsdk.conformance.checks_common",
    "rwsdk.conformance.checks_embodiment_meta",
    "rwsdk.conformance.checks_embodiment_model",
    "rwsdk.conformance.checks_embodiment_ik",
    "rwsdk.conformance.checks_reader",
    "rwsdk.conformance.checks_estimator",
    "rwsdk.conformance.checks_simulator",
)


class CheckFailed(Exception):
    """Raised by a check: the plugin does not conform. ``details`` are the numbers measured."""

    def __init__(self, reason: str, **details: Any):
        self.reason = reason
        self.details = details
        super().__init__(reason)


class CheckSkipped(Exception):
    """Raised by a check that cannot run on this plugin (no sample input, optional dependency missing)."""


@dataclass(frozen=True)
class Check:
    """One check: ``func(ctx)`` returns a pass detail (str, or (str, details dict)) or raises CheckFailed / CheckSkipped.

    ``kinds``: plugin kinds it applies to (``"*"`` for all); ``requires``: capabilities it needs, each entry
    one capability or alternatives ``"kinematics|frame_kinematics"`` (any one of them is enough).
    """

    check_id: str
    kinds: tuple[str, ...]
    requires: tuple[str, ...]
    func: Callable[[Any], Any]
    doc: str

    def applies_to(self, kind: str) -> bool:
        return "*" in self.kinds or kind in self.kinds


_CHECKS: dict[str, Check] = {}


def check(check_id: str, kinds: tuple[str, ...] | str, requires: tuple[str, ...] = ()) -> Callable:
    """Decorator registering a check function under ``check_id`` (ids are stable: never rename one)."""

    def deco(func: Callable[[Any], Any]) -> Callable[[Any], Any]:
        if check_id in _CHECKS and _CHECKS[check_id].func is not func:
            raise ValueError(f"duplicate conformance check id {check_id!r}")
        doc = (func.__doc__ or "").strip().splitlines()[0] if func.__doc__ else ""
        _CHECKS[check_id] = Check(check_id, (kinds,) if isinstance(kinds, str) else tuple(kinds), tuple(requires), func, doc)
        return func

    return deco


def all_checks() -> dict[str, Check]:
    """Every registered check by id (imports the check modules on first call)."""
    for mod in CHECK_MODULES:
        importlib.import_module(mod)
    return dict(_CHECKS)


def checks_for(kind: str) -> list[Check]:
    """The checks that apply to plugins of ``kind``, in a stable order (common checks last)."""
    cs = [c for c in all_checks().values() if c.applies_to(kind)]
    return sorted(cs, key=lambda c: (c.check_id.startswith("common."), CHECK_ORDER.get(c.check_id, 99), c.check_id))


CHECK_ORDER = {
    "embodiment.spec_valid": 0,
    "embodiment.licence_provenance": 1,
    "embodiment.pinocchio_model": 2,
    "embodiment.joint_order": 3,
    "embodiment.mujoco_agreement": 4,
    "embodiment.neutral_within_limits": 5,
    "embodiment.fk_deterministic": 6,
    "embodiment.jacobian_fd": 7,
    "embodiment.ik_roundtrip": 8,
    "embodiment.unreachable_within_limits": 9,
    "embodiment.typed_errors": 10,
    "embodiment.trajectory_roundtrip": 11,
    "common.declaration": 0,
    "common.pickle": 1,
    "common.performance": 2,
}
