"""Conformance tests collected by ``pytest --pyargs rwsdk.conformance --rwsdk-plugin NAME`` (skipped unless asked).

Each check runs once per plugin (results cached per session); the item for a check maps its status
to pytest's: fail / error / xpass -> failed, skip -> skipped, xfail -> xfailed.
"""

from __future__ import annotations

import functools
from typing import Any

import pytest

from rwsdk.conformance.pytest_plugin import requested


@functools.cache
def _report(name: str, kind: str | None, samples: tuple[str, ...], seed: int, enforce: bool, paths: tuple[str, ...]) -> Any:
    from pathlib import Path

    from rwsdk.cli.check import _registry
    from rwsdk.conformance import run_checks

    return run_checks(
        name, kind, registry=_registry([Path(p) for p in paths]), samples=samples, seed=seed, enforce_budget=enforce
    )


def _params(config: Any) -> list[Any]:
    from pathlib import Path

    from rwsdk.cli.check import _registry
    from rwsdk.conformance import checks_for, find_kind

    reg = _registry([Path(p) for p in config.getoption("--rwsdk-path")])
    out = []
    for name in requested(config):
        kind = config.getoption("--rwsdk-kind") or find_kind(name, reg)
        out += [pytest.param(name, kind, c.check_id, id=f"{name}:{c.check_id}") for c in checks_for(kind)]
    return out


def pytest_generate_tests(metafunc: Any) -> None:
    if "rwsdk_check" in metafunc.fixturenames:
        params = _params(metafunc.config) if requested(metafunc.config) else []
        if not params:
            params = [pytest.param(None, None, None, id="no-plugin-requested")]
        metafunc.parametrize(("rwsdk_plugin", "rwsdk_kind", "rwsdk_check"), params)


def test_conformance(request: Any, rwsdk_plugin: str | None, rwsdk_kind: str | None, rwsdk_check: str | None) -> None:
    if rwsdk_plugin is None:
        pytest.skip("no plugin requested: pass --rwsdk-plugin NAME")
    cfg = request.config
    report = _report(
        rwsdk_plugin, rwsdk_kind, tuple(cfg.getoption("--rwsdk-sample")), cfg.getoption("--rwsdk-seed"),
        cfg.getoption("--rwsdk-enforce-budget"), tuple(cfg.getoption("--rwsdk-path")),
    )  # fmt: skip
    r = report.result(rwsdk_check)
    if r.status == "skip":
        pytest.skip(r.reason)
    if r.status == "xfail":
        pytest.xfail(r.reason)
    if r.status in ("fail", "error", "xpass"):
        pytest.fail(f"{r.check_id} {r.status}: {r.reason}", pytrace=False)
