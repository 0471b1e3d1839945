"""run_checks: run the conformance checks on one plugin and return a structured :class:`Report`."""

from __future__ import annotations

import time
import traceback
from collections.abc import Iterable, Sequence
from typing import Any

from rwsdk.conformance.context import Context
from rwsdk.conformance.declaration import check_known, read_declaration, validate_kind
from rwsdk.conformance.registry import Check, CheckFailed, CheckSkipped, all_checks, checks_for
from rwsdk.conformance.results import CheckResult, Report
from rwsdk.errors import PluginNotFoundError


def find_kind(name: str, registry: Any) -> str:
    """The kind of the plugin called ``name`` (embodiments first, then the other kinds).

    Raises:
        PluginNotFoundError: no plugin of any kind has this name.
    """
    from rwsdk.plugins.protocols import KINDS

    for kind in ("embodiment", "reader", "estimator", "simulator", *KINDS):
        if name in registry.names(kind):
            return kind
    raise PluginNotFoundError("installed", name, sorted({n for k in KINDS for n in registry.names(k)}))


def _run_one(c: Check, ctx: Context) -> CheckResult:
    have = ctx.declaration.capabilities
    missing = [cap.replace("|", " or ") for cap in c.requires if not any(a in have for a in cap.split("|"))]
    if missing:
        how = "declared" if ctx.declaration.declared else "detected"
        return CheckResult(c.check_id, "skip", f"needs capability {', '.join(missing)}, not {how} by the plugin")
    start = time.perf_counter()
    details: dict[str, Any] = {}
    try:
        out = c.func(ctx)
        status, reason = "pass", ""
        if isinstance(out, tuple):
            reason, details = out
        elif out is not None:
            reason = str(out)
    except CheckFailed as exc:
        status, reason, details = "fail", exc.reason, exc.details
    except CheckSkipped as exc:
        status, reason = "skip", str(exc)
    except Exception as exc:  # the plugin crashed inside a check: a conformance defect in itself
        last = traceback.extract_tb(exc.__traceback__)[-1]
        status, reason = "error", f"{type(exc).__name__}: {exc} ({last.filename}:{last.lineno})"
    seconds = time.perf_counter() - start
    xf = ctx.declaration.expected_failures.get(c.check_id)
    if xf is not None:
        if status in ("fail", "error"):
            status, reason = "xfail", f"expected failure ({xf}): {reason}"
        elif status == "pass":
            status, reason = "xpass", f"declared as an expected failure ({xf}) but passed: remove the declaration"
    return CheckResult(c.check_id, status, reason, seconds, details)


def run_checks(
    name: str,
    kind: str | None = None,
    *,
    registry: Any = None,
    select: Iterable[str] | None = None,
    samples: Sequence[Any] = (),
    seed: int = 0,
    samples_n: int = 40,
    enforce_budget: bool = False,
) -> Report:
    """Run every conformance check that applies to plugin ``name`` and return the results.

    Args:
        name: plugin name (entry-point name).
        kind: plugin kind (default: found from the name).
        registry: a :class:`rwsdk.Registry` (default: the installed distributions).
        select: check ids or id prefixes (``"embodiment.fk"``) to run; default all.
        samples: extra sample inputs (readers: files or folders to read; estimators: inputs to estimate from).
        seed: base seed of the random samples; samples_n: random configurations / poses per sampling check.
        enforce_budget: make ``common.performance`` fail when a measured number exceeds its budget.

    Raises:
        PluginNotFoundError / PluginLoadError / DuplicatePluginError: the plugin cannot be found or loaded.
    """
    from rwsdk.plugins.registry import default_registry

    registry = registry if registry is not None else default_registry()
    kind = kind or find_kind(name, registry)
    validate_kind(kind)
    plugin = registry.get(kind, name)
    record = registry.record(kind, name)
    decl = read_declaration(plugin, kind, tuple(samples))
    known = set(all_checks())
    problems = [*decl.problems, *check_known(decl, known)]
    ctx = Context(name, kind, plugin, decl, registry=registry, seed=seed, samples_n=samples_n, enforce_budget=enforce_budget)
    ctx.cache["declaration_problems"] = problems
    ctx.factory = getattr(registry, "_eps", {}).get((kind, name))
    chosen = checks_for(kind)
    if select is not None:
        sel = tuple(select)
        chosen = [c for c in chosen if any(c.check_id == s or c.check_id.startswith(s) for s in sel)]
    try:
        results = tuple(_run_one(c, ctx) for c in chosen)
    finally:
        ctx.close()
    return Report(name, kind, record.distribution, record.version, decl.capabilities, decl.declared, results)
