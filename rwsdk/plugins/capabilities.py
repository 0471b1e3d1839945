"""Declared optional abilities of a plugin: read once from its ``capabilities`` attribute, verified, asked by name.

A plugin says what it can do beyond its protocol's required methods in a class attribute
``capabilities: frozenset[str]`` (names from :data:`rwsdk.plugins.protocols.CAPABILITIES`). Nothing in
rwsdk looks for a method, reads a signature or an annotation to find out: it asks :func:`has_capability`.
"""

from __future__ import annotations

import inspect
from collections.abc import Set
from typing import Any

from rwsdk.errors import ValidationError
from rwsdk.plugins.protocols import CAPABILITIES

KNOWN: frozenset[str] = frozenset(c for table in CAPABILITIES.values() for c in table)
"""Every capability name of every kind."""


def capabilities_of(plugin: Any) -> frozenset[str]:
    """The capabilities ``plugin`` declares (an empty set when it declares none).

    Raises:
        ValidationError: ``capabilities`` is not a set of strings (a plain string would read as its letters).
    """
    declared = getattr(plugin, "capabilities", frozenset())  # not declared: no optional ability
    if not isinstance(declared, Set) or not all(isinstance(c, str) for c in declared):
        raise ValidationError(
            f"{type(plugin).__name__}.capabilities", "a frozenset of capability names", f"{type(declared).__name__} {declared!r}"
        )
    return frozenset(declared)


def has_capability(plugin: Any, capability: str) -> bool:
    """Whether ``plugin`` declares ``capability``.

    Raises:
        ValidationError: ``capability`` is no known capability name (a typo in the caller), or the declaration
            is malformed.
    """
    if capability not in KNOWN:
        raise ValidationError("capability", "one of " + ", ".join(sorted(KNOWN)), repr(capability))
    return capability in capabilities_of(plugin)


def _has_member(plugin: Any, member: str) -> bool:
    if member.endswith("()"):
        return callable(getattr(plugin, member[:-2], None))
    return inspect.getattr_static(plugin, member, None) is not None  # a property is not evaluated (no model loaded)


def capability_problems(kind: str, plugin: Any) -> list[str]:
    """What is wrong with the declaration of a plugin of ``kind``: a declared capability without its members.

    Names this rwsdk does not know are left to the conformance suite (``common.declaration``): a plugin
    written for a newer rwsdk still loads.
    """
    try:
        declared = capabilities_of(plugin)
    except ValidationError as exc:
        return [str(exc)]
    table = CAPABILITIES.get(kind, {})
    problems = []
    for cap in sorted(declared & table.keys()):
        missing = [m for m in table[cap] if not _has_member(plugin, m)]
        if missing:
            problems.append(f"declares capability {cap!r} without {', '.join(missing)}")
    return problems
