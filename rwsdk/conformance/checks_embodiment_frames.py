"""Helpers of the embodiment checks (``checks_embodiment_model``, ``checks_embodiment_ik``): the typed-error probe
and the posture-in-limits rule. The checks themselves are written once over the kinematics protocol of
:mod:`rwsdk.conformance.frames`, for every embodiment kind.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from rwsdk.plugins.capabilities import has_capability


def expect_typed_error(label: str, fn: Callable[[], Any], allow: tuple[type, ...], problems: list[str]) -> None:
    """Call ``fn``; append to ``problems`` unless it raised an :mod:`rwsdk.errors` error or one of ``allow``."""
    from rwsdk.errors import RwsdkError

    try:
        fn()
    except (RwsdkError, *allow):
        return
    except Exception as exc:
        problems.append(f"{label}: raised {type(exc).__name__} ({exc}), expected an rwsdk.errors error")
        return
    problems.append(f"{label}: accepted without an error")


def posture_problems(plugin: Any, joint_names: Any, neutral: Any, lo: np.ndarray, hi: np.ndarray, source: str) -> list[str]:
    """Problems of ``neutral`` and the plugin's ``info()['home']`` against [lo, hi], and of ``joint_limits()``
    against them (``source`` names where lo / hi come from, for the message)."""
    problems = []
    for label, q in (("neutral()", neutral), ("info()['home']", plugin.info().get("home"))):
        if q is None:
            continue
        q = np.asarray(q, float)
        if q.shape != lo.shape:
            problems.append(f"{label} has shape {q.shape}, expected {lo.shape}")
            continue
        out = [f"{joint_names[i]}={q[i]:.4g} not in [{lo[i]:.4g}, {hi[i]:.4g}]" for i in np.flatnonzero((q < lo) | (q > hi))]
        if out:
            problems.append(f"{label}: " + ", ".join(out))
    if has_capability(plugin, "joint_limits"):
        pl, pu = plugin.joint_limits()
        if not (np.array_equal(pl, lo) and np.array_equal(pu, hi)):
            problems.append(f"joint_limits() differs from {source} lower / upper")
    return problems
