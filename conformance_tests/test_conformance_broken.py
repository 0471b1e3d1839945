"""Meta-tests: deliberately broken plugins (real distributions in a temporary site) each fail exactly the check they
break, and their unbroken twins pass every check."""

from __future__ import annotations

import functools
import subprocess
import sys
from pathlib import Path

import broken_plugins as bp
import conformance_helpers as helpers
import pytest

from rwsdk.conformance import run_checks


def _dist(site: Path, dist: str, prefix: str, base: str, plugins: dict, group: str, target: str) -> None:
    mods = {f"{prefix}base": base, **{f"{prefix}{k}": f"from {prefix}base import *\n" + src for k, (src, _) in plugins.items()}}
    helpers.make_dist(site, dist, mods, {group: {k: f"{prefix}{k}:{target}" for k in plugins}})


@functools.cache
def _site(root: str) -> Path:
    site = Path(root)
    _dist(site, "rwtest-broken-arms", "rwtest_arm_", bp.BASE, bp.EMBODIMENTS, "rwsdk.embodiments", "_factory")
    for k in bp.EMBODIMENTS:  # entry points name a zero-argument factory
        with (site / f"rwtest_arm_{k}.py").open("a") as fh:
            fh.write("\n\ndef _factory():\n    return make(Plugin)\n")
    _dist(site, "rwtest-broken-hands", "rwtest_hand_", bp.HAND_BASE, bp.HANDS, "rwsdk.embodiments", "_factory")
    for k in bp.HANDS:
        with (site / f"rwtest_hand_{k}.py").open("a") as fh:
            fh.write("\n\ndef _factory():\n    return make(Plugin)\n")
    _dist(site, "rwtest-broken-readers", "rwtest_csv_", bp.READER, bp.READERS, "rwsdk.readers", "Plugin")
    (site / "csv_hands_sample.csv").write_text(bp.sample_csv())
    _dist(site, "rwtest-broken-estimators", "rwtest_est_", bp.ESTIMATOR, bp.ESTIMATORS, "rwsdk.estimators", "Plugin")
    helpers.make_dist(site, "rwtest-video-estimator", {"rwtest_video_est": bp.VIDEO_ESTIMATOR},
                      {"rwsdk.estimators": {"video_unavailable": "rwtest_video_est:Plugin"}})  # fmt: skip
    _dist(site, "rwtest-recording-estimators", "rwtest_rec_", bp.RECORDING_ESTIMATOR, bp.RECORDING_ESTIMATORS,
          "rwsdk.estimators", "Plugin")  # fmt: skip
    helpers.gappy_native(site)[0].rename(site / "rwtest_native_sample.npz")
    _dist(site, "rwtest-broken-native", "rwtest_native_", bp.NATIVE_READER, bp.NATIVE_READERS, "rwsdk.readers", "Plugin")
    _dist(site, "rwtest-broken-simulators", "rwtest_sim_", bp.SIMULATOR, bp.SIMULATORS, "rwsdk.simulators", "Plugin")
    return site


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    return _site(str(tmp_path_factory.mktemp("broken-site")))


@functools.cache
def _report(site: Path, kind: str, name: str, enforce: bool = False):
    from rwsdk.plugins.registry import Registry

    if str(site) not in sys.path:
        sys.path.insert(0, str(site))
    reg = Registry(paths=[str(site), *sys.path])  # the broken plugins plus the installed ones they build on
    return run_checks(name, kind, registry=reg, samples_n=20, enforce_budget=enforce)


CASES = [("embodiment", k, v[1]) for k, v in bp.EMBODIMENTS.items()]
CASES += [("embodiment", k, v[1]) for k, v in bp.HANDS.items()]
CASES += [("reader", k, v[1]) for k, v in bp.READERS.items()]
CASES += [("estimator", k, v[1]) for k, v in bp.ESTIMATORS.items()]
CASES += [("estimator", k, v[1]) for k, v in bp.RECORDING_ESTIMATORS.items()]
CASES += [("reader", k, v[1]) for k, v in bp.NATIVE_READERS.items()]
CASES += [("simulator", k, v[1]) for k, v in bp.SIMULATORS.items()]

ENFORCED_BUDGET_TWINS = {"tiny_budget": "common.performance"}
"""Broken plugins that fail their check only under ``enforce_budget`` (see the budget test)."""


@pytest.mark.parametrize(("kind", "name", "breaks"), CASES, ids=[c[1] for c in CASES])
def test_broken_plugin_fails_exactly_the_check_it_breaks(site: Path, kind: str, name: str, breaks: str | None) -> None:
    report = _report(site, kind, name)
    failing = [r.check_id for r in report.results if r.failed]
    assert failing == ([breaks] if breaks else []), report.table()
    assert report.ok is (breaks is None)


def test_every_check_id_has_a_broken_twin() -> None:
    """Each registered check id is the one check some broken plugin here fails: a check without a twin could
    pass everything (a check that cannot fail) and no test would notice."""
    from rwsdk.conformance import all_checks

    twinned = {breaks for _, _, breaks in CASES if breaks} | set(ENFORCED_BUDGET_TWINS.values())
    missing = sorted(set(all_checks()) - twinned)
    assert not missing, f"check ids without a broken-plugin twin in broken_plugins.py: {missing}"
    assert not twinned - set(all_checks()), twinned - set(all_checks())


def test_state_restore_changes_the_state_before_restoring(site: Path) -> None:
    """The good simulator's state_restore saw the state change (a no-op set_state cannot pass by replaying the
    same trajectory again) and the no-op twin fails with the restored state differing."""
    good = _report(site, "simulator", "good_sim").result("simulator.state_restore")
    assert good.status == "pass" and "changed the state" in good.reason, good.reason
    noop = _report(site, "simulator", "sim_state_noop").result("simulator.state_restore")
    assert noop.status == "fail" and "restored state differs" in noop.reason, noop.reason


def test_stale_expected_failure_is_reported_as_xpass(site: Path) -> None:
    r = _report(site, "embodiment", "stale_expected_failure").result("embodiment.fk_deterministic")
    assert r.status == "xpass" and "remove the declaration" in r.reason


def test_bad_spec_reports_every_problem_at_once(site: Path) -> None:
    r = _report(site, "embodiment", "bad_spec").result("embodiment.spec_valid")
    assert r.status == "fail"
    assert len(r.details["problems"]) == 4, r.details["problems"]  # kind, maker, dof, tags


def test_declared_capabilities_gate_checks(site: Path) -> None:
    """An estimator that does not declare ``batch`` skips batch_equals_single with the capability named."""
    r = _report(site, "estimator", "closure_est").result("estimator.batch_equals_single")
    assert r.status == "skip" and "batch" in r.reason


def test_an_unavailable_sample_input_estimator_skips_with_its_reason(site: Path) -> None:
    report = _report(site, "estimator", "video_unavailable")
    r = report.result("estimator.batch_equals_single")
    assert r.status == "skip" and "its runtime is not installed here" in r.reason
    assert report.ok


def test_cli_check_on_broken_plugins_outside_the_project(site: Path) -> None:
    """`rwsdk check NAME --path DIR --json` exits 1 for a broken plugin and 0 for its twin, in a fresh process."""
    import json

    def run(name: str) -> tuple[int, dict]:
        p = subprocess.run(
            [sys.executable, "-m", "rwsdk", "check", name, "--path", str(site), "--json", "--samples-n", "10"],
            capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        return p.returncode, json.loads(p.stdout)

    code, doc = run("csv_invents_frames")
    assert code == 1 and doc["ok"] is False
    failing = [r["check"] for r in doc["reports"][0]["results"] if r["status"] in ("fail", "error", "xpass")]
    assert failing == ["reader.no_invented_frames"]
    code, doc = run("csv_hands")
    assert code == 0 and doc["ok"] is True


def test_budget_is_reported_and_enforced_only_when_asked(site: Path) -> None:
    free = _report(site, "embodiment", "tiny_budget").result("common.performance")
    assert free.status == "pass" and "not enforced" in free.reason and free.details["fk_ms"] > 1e-9
    enforced = _report(site, "embodiment", "tiny_budget", True)
    assert [r.check_id for r in enforced.results if r.failed] == ["common.performance"]
    assert "over budget: fk_ms" in enforced.result("common.performance").reason


def test_pytest_plugin_runs_the_same_checks(site: Path, tmp_path: Path) -> None:
    """`pytest --pyargs rwsdk.conformance --rwsdk-plugin NAME`: one item per check, the broken one fails."""
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--pyargs", "rwsdk.conformance"]
    p = subprocess.run(
        [*cmd, "--rwsdk-plugin", "csv_invents_frames", "--rwsdk-path", str(site)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert p.returncode == 1, p.stdout[-2000:]
    assert "1 failed" in p.stdout and "csv_invents_frames:reader.no_invented_frames" in p.stdout
    idle = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert idle.returncode == 0 and "1 skipped" in idle.stdout  # does nothing unless asked
