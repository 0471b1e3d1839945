"""Structured results of conformance checks: one :class:`CheckResult` per check, one :class:`Report` per plugin."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

STATUSES = ("pass", "fail", "error", "skip", "xfail", "xpass")
"""``pass``; ``fail`` (the check found a defect); ``error`` (the check crashed on the plugin: a defect too);
``skip`` (a capability the plugin does not declare); ``xfail`` (failed as the plugin's project declares);
``xpass`` (declared as an expected failure but passed: reported as a failure, the declaration is stale)."""

FAILING = ("fail", "error", "xpass")


@dataclass(frozen=True)
class CheckResult:
    """The outcome of one check on one plugin.

    Attributes:
        check_id: stable id, e.g. ``"embodiment.fk_deterministic"``.
        status: one of :data:`STATUSES`.
        reason: why (the failure, the skip reason, the expected-failure reason); the pass detail otherwise.
        seconds: wall time of the check [s].
        details: numbers the check measured (JSON-serialisable).
    """

    check_id: str
    status: str
    reason: str = ""
    seconds: float = 0.0
    details: dict[str, Any] = field(default_factory=dict)

    @property
    def failed(self) -> bool:
        return self.status in FAILING

    def to_dict(self) -> dict[str, Any]:
        return {
            "check": self.check_id,
            "status": self.status,
            "reason": self.reason,
            "seconds": round(self.seconds, 4),
            "details": self.details,
        }


@dataclass(frozen=True)
class Report:
    """All results for one plugin.

    Attributes:
        plugin: plugin name; kind: plugin kind; distribution / version: where it comes from.
        capabilities: the capabilities the checks were selected by; declared: whether the plugin declared them.
    """

    plugin: str
    kind: str
    distribution: str | None
    version: str | None
    capabilities: tuple[str, ...]
    declared: bool
    results: tuple[CheckResult, ...]

    @property
    def ok(self) -> bool:
        """True when no check failed, errored or passed unexpectedly."""
        return not any(r.failed for r in self.results)

    def result(self, check_id: str) -> CheckResult:
        """The result of ``check_id`` (KeyError when the check did not run)."""
        for r in self.results:
            if r.check_id == check_id:
                return r
        raise KeyError(check_id)

    def by_status(self, status: str) -> list[str]:
        """Ids of the checks with ``status``."""
        return [r.check_id for r in self.results if r.status == status]

    def to_dict(self) -> dict[str, Any]:
        counts = {s: len(self.by_status(s)) for s in STATUSES}
        return {
            "plugin": self.plugin,
            "kind": self.kind,
            "distribution": self.distribution,
            "version": self.version,
            "capabilities": list(self.capabilities),
            "capabilities_declared": self.declared,
            "ok": self.ok,
            "counts": counts,
            "results": [r.to_dict() for r in self.results],
        }

    def table(self, width: int = 110) -> str:
        """A readable table: check id / result / seconds / reason (one line each, reason cut at ``width``)."""
        rows = [("CHECK", "RESULT", "SECONDS", "REASON")]
        for r in self.results:
            reason = " ".join(r.reason.split())
            rows.append(
                (r.check_id, r.status.upper(), f"{r.seconds:.3f}", reason[:width] + ("..." if len(reason) > width else ""))
            )
        widths = [max(len(row[i]) for row in rows) for i in range(3)]
        lines = [f"{self.kind} {self.plugin!r} ({self.distribution or '?'} {self.version or ''})".rstrip()]
        for row in rows:
            lines.append("  ".join(x.ljust(w) for x, w in zip(row[:3], widths)) + "  " + row[3])
        counts = ", ".join(f"{len(self.by_status(s))} {s}" for s in STATUSES if self.by_status(s))
        lines.append(("OK" if self.ok else "FAILED") + f": {counts}")
        return "\n".join(line.rstrip() for line in lines)
