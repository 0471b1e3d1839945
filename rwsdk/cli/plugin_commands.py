"""Sub-commands contributed by plugin distributions (entry-point group ``rwsdk.commands``).

Each installed command plugin (:class:`rwsdk.plugins.protocols.Command`) becomes ``rwsdk NAME``. The core never
imports a plugin for them: ``rwsdk run`` comes from rwsdk-export, ``rwsdk view`` from rwsdk-viewer, through the
registry. A command plugin that fails to load, or whose ``add_arguments`` raises, is still listed: running it
prints why it is broken and exits 1; the other commands are unaffected. A first-party command whose distribution
is not installed is listed too, and running it names the distribution to install.
"""

from __future__ import annotations

import argparse
import warnings
from typing import Any, NoReturn

from rwsdk.errors import MissingDependencyError, PluginError, PluginLoadError

FIRST_PARTY: dict[str, tuple[str, str, str]] = {
    "run": ("rwsdk_export", "pipeline", "rwsdk-export"),
    "view": ("rwsdk_viewer", "viser", "rwsdk-viewer"),
}
"""Command name -> (module, pip extra, distribution) of the first-party commands, for the install hint."""


def _unavailable(sub: Any, name: str, help: str, error: Exception) -> None:
    """``rwsdk NAME ...`` (any arguments) raises ``error``: the CLI prints it on one line and exits 1."""

    def fail(args: argparse.Namespace) -> NoReturn:
        raise error

    p = sub.add_parser(name, help=help, add_help=False, prefix_chars="\0")  # no options: every argument is taken
    p.add_argument("arguments", nargs="*", help=argparse.SUPPRESS)
    p.set_defaults(func=fail)


def register(sub: Any, registry: Any, taken: frozenset[str] = frozenset()) -> list[str]:
    """Add one sub-command per command plugin of ``registry`` to argparse sub-parsers ``sub``; their names.

    ``taken``: names of the core's own sub-commands; a plugin claiming one is ignored with a ``RuntimeWarning``.
    A name claimed by two distributions is listed and, when run, says so (``DuplicatePluginError``).
    """
    installed = {r.name for r in registry.records("command", load=False)}  # duplicates included
    names = sorted(installed | set(FIRST_PARTY))
    for name in names:
        if name not in installed:
            module, extra, dist = FIRST_PARTY[name]
            _unavailable(sub, name, f"(not installed: pip install {dist})", MissingDependencyError(module, extra, dist))
            continue
        rec = registry.record("command", name)
        if name in taken:
            warnings.warn(
                f"command plugin {name!r} (from {rec.distribution}) is ignored: rwsdk has its own {name!r} command",
                RuntimeWarning,
                stacklevel=2,
            )
            continue
        try:
            cmd = registry.get("command", name)
            parent = argparse.ArgumentParser(add_help=False)
            cmd.add_arguments(parent)
        except PluginError as exc:
            _unavailable(sub, name, f"(broken plugin from {rec.distribution})", exc)
            continue
        except Exception as exc:  # add_arguments of a third-party command raised: the others still work
            err = PluginLoadError("command", name, rec.distribution, f"add_arguments raised {type(exc).__name__}: {exc}")
            _unavailable(sub, name, f"(broken plugin from {rec.distribution})", err)
            continue
        p = sub.add_parser(name, help=cmd.help, parents=[parent])
        p.set_defaults(func=cmd.run)
    return names
