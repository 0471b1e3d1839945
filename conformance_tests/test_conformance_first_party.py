"""The conformance suite over every installed first-party plugin: one test per (plugin, check).

Models load once per session (the default registry caches plugins); each plugin's report is computed once.
"""

from __future__ import annotations

import conformance_helpers as helpers
import pytest

from rwsdk.conformance import checks_for
from rwsdk.errors import PluginError
from rwsdk.plugins.registry import default_registry


def _first_party() -> list[tuple[str, str, str]]:
    recs = default_registry().records(load=False)
    return sorted(
        (r.kind, r.name, r.distribution) for r in recs if r.distribution in helpers.FIRST_PARTY_DISTS and r.status != "duplicate"
    )


def _report(kind: str, name: str, tmp: str):
    return helpers.first_party_report(kind, name, tmp)


def _checked(kind: str, name: str, tmp: str):
    report = _report(kind, name, tmp)
    if isinstance(report, PluginError):
        pytest.skip(f"{name} does not load (see test_first_party_plugin_loads): {report}")
    return report


@pytest.mark.parametrize(("kind", "name", "dist"), _first_party(), ids=[f"{k}:{n}" for k, n, _ in _first_party()])
def test_first_party_plugin_loads(kind: str, name: str, dist: str, sample_dir: str) -> None:
    report = _report(kind, name, sample_dir)
    assert not isinstance(report, PluginError), str(report)
    assert report.distribution == dist


@pytest.fixture(scope="session")
def sample_dir(tmp_path_factory) -> str:
    return str(tmp_path_factory.mktemp("conformance-samples"))


PARAMS = []
for _kind, _name, _dist in _first_party():
    for _c in checks_for(_kind):
        marks = []
        reason = helpers.KNOWN_FAILURES.get((_name, _c.check_id))
        if reason:
            marks.append(pytest.mark.xfail(strict=True, reason=reason))
        elif (_dist, _c.check_id) in helpers.KNOWN_DIST_FAILURES:  # order-dependent upstream: not strict
            marks.append(pytest.mark.xfail(strict=False, reason=helpers.KNOWN_DIST_FAILURES[(_dist, _c.check_id)]))
        PARAMS.append(pytest.param(_kind, _name, _c.check_id, id=f"{_name}:{_c.check_id}", marks=marks))


@pytest.mark.parametrize(("kind", "name", "check_id"), PARAMS)
def test_first_party_plugin_conforms(kind: str, name: str, check_id: str, sample_dir: str) -> None:
    r = _checked(kind, name, sample_dir).result(check_id)
    if r.status == "skip":
        pytest.skip(r.reason)
    assert r.status in ("pass", "xfail"), f"{name} {check_id} {r.status}: {r.reason}"


def test_every_first_party_kind_is_covered() -> None:
    kinds = {k for k, _, _ in _first_party()}
    assert {"embodiment", "reader", "estimator"} <= kinds, kinds


def test_reader_samples_state_their_gaps(sample_dir: str) -> None:
    """The first-party readers keep gaps: the stated valid-frame counts are below the frame counts and are met."""
    s = helpers.reader_samples(sample_dir)
    for name in ("native", "mediapipe"):
        spec = s[name][0]
        assert spec["valid_frames"]["hand:right"] < spec["frames"]
        assert _checked("reader", name, sample_dir).result("reader.no_invented_frames").status == "pass"
