"""Entry-point plugin registry.

Plugins are discovered through ``importlib.metadata`` entry points in the groups
``rwsdk.embodiments``, ``rwsdk.estimators``, ``rwsdk.simulators``, ``rwsdk.readers``,
``rwsdk.exporters``, ``rwsdk.augmenters`` and ``rwsdk.commands``. Discovery reads metadata only; a plugin's code
is imported the first time it is asked for, validated against its protocol (its name, the required methods, and
the members of each capability it declares), and cached. A plugin
that fails to import or validate is recorded as ``broken`` with its error and never affects the
others. The same name claimed by two distributions in one group is an error for that name.
"""

from __future__ import annotations

import functools
import importlib.metadata as md
import traceback
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from rwsdk.errors import DuplicatePluginError, PluginLoadError, PluginNotFoundError, ValidationError
from rwsdk.plugins.capabilities import capability_problems
from rwsdk.plugins.protocols import KINDS, REQUIRED_METHODS, REQUIRED_TEXT, group_of


@dataclass(frozen=True)
class PluginRecord:
    """What the registry knows about one plugin.

    ``status`` is ``"unloaded"`` (found, not imported yet), ``"loaded"``, ``"broken"`` or
    ``"duplicate"``; ``error`` says why for the last two.
    """

    name: str
    kind: str
    value: str
    distribution: str | None
    version: str | None
    status: str = "unloaded"
    error: str | None = None
    tags: tuple[str, ...] = field(default=())

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "kind": self.kind,
            "entry_point": self.value,
            "distribution": self.distribution,
            "version": self.version,
            "status": self.status,
            "error": self.error,
            "tags": list(self.tags),
        }


def _check_kind(kind: str) -> None:
    if kind not in KINDS:
        raise ValidationError("plugin kind", "one of " + ", ".join(KINDS), repr(kind))


class Registry:
    """Plugins found in the installed distributions (or in ``paths`` when given).

    Args:
        paths: directories to scan for distribution metadata instead of ``sys.path``.
    """

    def __init__(self, paths: Sequence[str] | None = None):
        self._paths = list(paths) if paths is not None else None
        self._records: dict[tuple[str, str], PluginRecord] = {}
        self._eps: dict[tuple[str, str], md.EntryPoint] = {}
        self._loaded: dict[tuple[str, str], Any] = {}
        self._discover()

    # -- discovery -----------------------------------------------------------------------------

    def _discover(self) -> None:
        dists = md.distributions(path=self._paths) if self._paths is not None else md.distributions()
        claims: dict[tuple[str, str], list[tuple[md.Distribution, md.EntryPoint]]] = {}
        seen: set[tuple[str, str, str]] = set()
        for dist in dists:
            dname = dist.metadata["Name"] if dist.metadata else None
            for ep in dist.entry_points:
                kind = next((k for k in KINDS if group_of(k) == ep.group), None)
                if kind is None:
                    continue
                key = (str(dname).lower(), ep.group, ep.name)
                if key in seen:  # the same distribution found twice on the path
                    continue
                seen.add(key)
                claims.setdefault((kind, ep.name), []).append((dist, ep))
        for (kind, name), found in claims.items():
            dist, ep = found[0]
            rec = PluginRecord(name, kind, ep.value, dist.metadata["Name"], dist.version)
            if len(found) > 1:
                names = [f"{d.metadata['Name']} {d.version}" for d, _ in found]
                rec = replace(
                    rec, status="duplicate", error=str(DuplicatePluginError(kind, name, names)), distribution=", ".join(names)
                )
            self._records[(kind, name)] = rec
            self._eps[(kind, name)] = ep

    # -- queries -------------------------------------------------------------------------------

    def names(self, kind: str) -> list[str]:
        """Names of the plugins of ``kind`` that are not duplicates (loaded or not)."""
        _check_kind(kind)
        return sorted(n for (k, n), r in self._records.items() if k == kind and r.status != "duplicate")

    def records(self, kind: str | None = None, load: bool = True) -> list[PluginRecord]:
        """Records of all plugins (of ``kind``); with ``load`` every plugin is imported first."""
        if kind is not None:
            _check_kind(kind)
        keys = sorted(k for k in self._records if kind is None or k[0] == kind)
        if load:
            for k in keys:
                if self._records[k].status == "unloaded":
                    try:
                        self.get(*k)
                    except PluginLoadError:
                        pass
        return [self._records[k] for k in keys]

    def record(self, kind: str, name: str) -> PluginRecord:
        _check_kind(kind)
        if (kind, name) not in self._records:
            raise PluginNotFoundError(kind, name, self.names(kind))
        return self._records[(kind, name)]

    def get(self, kind: str, name: str) -> Any:
        """The plugin object; imports and validates it on first use.

        Raises:
            PluginNotFoundError: no plugin of ``kind`` named ``name``.
            DuplicatePluginError: several distributions claim ``name``.
            PluginLoadError: it fails to import, to construct or to validate.
        """
        rec = self.record(kind, name)
        key = (kind, name)
        if key in self._loaded:
            return self._loaded[key]
        if rec.status == "duplicate":
            raise DuplicatePluginError(kind, name, rec.distribution.split(", ") if rec.distribution else [])
        if rec.status == "broken":
            raise PluginLoadError(kind, name, rec.distribution, rec.error or "broken")
        try:
            factory = self._eps[key].load()
            plugin = factory() if callable(factory) else factory
            self._validate(kind, name, plugin)
        except Exception as exc:  # a broken plugin must never take the others down
            reason = f"{type(exc).__name__}: {exc}" if not isinstance(exc, PluginLoadError) else exc.reason
            last = traceback.extract_tb(exc.__traceback__)[-1:] if exc.__traceback__ else []
            where = f" ({last[0].filename}:{last[0].lineno})" if last and not isinstance(exc, PluginLoadError) else ""
            self._records[key] = replace(rec, status="broken", error=reason + where)
            raise PluginLoadError(kind, name, rec.distribution, reason) from exc
        tags: Iterable[str] = ()
        if kind == "embodiment":
            try:
                tags = tuple(plugin.info().get("tags", ()))
            except Exception:  # info() is validated by the conformance suite, not here
                tags = ()
        self._records[key] = replace(rec, status="loaded", tags=tuple(tags))
        self._loaded[key] = plugin
        return plugin

    @staticmethod
    def _validate(kind: str, name: str, plugin: Any) -> None:
        pname = getattr(plugin, "name", None)
        if pname != name:
            raise PluginLoadError(kind, name, None, f"its name attribute is {pname!r}, the entry point says {name!r}")
        missing = [m for m in REQUIRED_METHODS[kind] if not callable(getattr(plugin, m, None))]
        if missing:
            raise PluginLoadError(
                kind, name, None, f"missing method(s) {', '.join(m + '()' for m in missing)} of the {kind} protocol"
            )
        blank = [
            a for a in REQUIRED_TEXT.get(kind, ()) if not isinstance(getattr(plugin, a, None), str) or not getattr(plugin, a)
        ]
        if blank:
            raise PluginLoadError(kind, name, None, f"{', '.join(blank)} must be a non-empty string ({kind} protocol)")
        problems = capability_problems(kind, plugin)
        if problems:
            raise PluginLoadError(kind, name, None, "; ".join(problems))


@functools.cache
def default_registry() -> Registry:
    """The registry of the installed distributions, built once per process."""
    return Registry()


def get_plugin(kind: str, name: str) -> Any:
    """Shortcut for ``default_registry().get(kind, name)``."""
    return default_registry().get(kind, name)


def list_plugins(kind: str | None = None, load: bool = True) -> list[PluginRecord]:
    """Shortcut for ``default_registry().records(kind, load)``."""
    return default_registry().records(kind, load)
