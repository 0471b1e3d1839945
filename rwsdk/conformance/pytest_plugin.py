"""The ``pytest11`` plugin: ``pytest --pyargs rwsdk.conformance --rwsdk-plugin NAME``.

Does nothing unless ``--rwsdk-plugin`` is given: it only adds options. The tests live in
:mod:`rwsdk.conformance.test_conformance_suite`, one pytest item per check id, each mapped to
pass / fail / skip / xfail (an unexpected pass of a declared expected failure fails).
"""

from __future__ import annotations

from typing import Any


def pytest_addoption(parser: Any) -> None:
    g = parser.getgroup("rwsdk", "rwsdk plugin conformance")
    g.addoption("--rwsdk-plugin", action="append", default=[], metavar="NAME", help="plugin to check (repeatable)")
    g.addoption("--rwsdk-kind", default=None, metavar="KIND", help="plugin kind (default: found from the name)")
    g.addoption("--rwsdk-sample", action="append", default=[], metavar="PATH", help="sample input for readers (repeatable)")
    g.addoption("--rwsdk-seed", type=int, default=0, help="base seed of the random samples")
    g.addoption("--rwsdk-enforce-budget", action="store_true", default=False, help="enforce the performance budget")
    g.addoption("--rwsdk-path", action="append", default=[], metavar="DIR", help="also look for plugin distributions in DIR")


def requested(config: Any) -> list[str]:
    """Plugin names given with --rwsdk-plugin (empty when the option is not registered or not given)."""
    try:
        return list(config.getoption("--rwsdk-plugin"))
    except ValueError:
        return []
