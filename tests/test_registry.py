"""Entry-point registry against real distribution metadata written to a temporary site dir."""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import pytest

from rwsdk import errors
from rwsdk.plugins import Registry

GOOD = """
class Reader:
    name = "good"
    def sniff(self, path): return str(path).endswith(".good")
    def read(self, path, **options): raise NotImplementedError
    def describe(self): return {"format": "good"}
"""


def make_dist(site: Path, dist: str, version: str, modules: dict[str, str], entry_points: dict[str, dict[str, str]]) -> None:
    for mod, src in modules.items():
        (site / f"{mod}.py").write_text(textwrap.dedent(src))
    info = site / f"{dist.replace('-', '_')}-{version}.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: {version}\n")
    lines = []
    for group, eps in entry_points.items():
        lines.append(f"[{group}]")
        lines += [f"{k} = {v}" for k, v in eps.items()]
    (info / "entry_points.txt").write_text("\n".join(lines) + "\n")


@pytest.fixture
def site(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))
    yield tmp_path
    for mod in [m for m in sys.modules if m.startswith("rwtest_")]:
        del sys.modules[mod]


def test_registry_loads_lazily_validates_and_isolates_broken_plugins(site):
    make_dist(
        site,
        "rwtest-good",
        "1.2.3",
        {
            "rwtest_good": GOOD,
            "rwtest_syntax": "def broken(:\n",
            "rwtest_incomplete": "class R:\n    name = 'incomplete'\n    def sniff(self, p): return False\n",
        },
        {
            "rwsdk.readers": {
                "good": "rwtest_good:Reader",
                "syntax": "rwtest_syntax:Reader",
                "incomplete": "rwtest_incomplete:R",
                "misnamed": "rwtest_good:Reader",
            },
            "console_scripts": {"ignored": "x:y"},
        },
    )
    reg = Registry(paths=[str(site)])
    assert reg.names("reader") == ["good", "incomplete", "misnamed", "syntax"]
    assert "rwtest_good" not in sys.modules  # discovery imports nothing
    good = reg.get("reader", "good")
    assert good.sniff("a.good") and "rwtest_good" in sys.modules
    rec = reg.record("reader", "good")
    assert (rec.status, rec.distribution, rec.version) == ("loaded", "rwtest-good", "1.2.3")
    with pytest.raises(errors.PluginLoadError, match="SyntaxError"):
        reg.get("reader", "syntax")
    with pytest.raises(errors.PluginLoadError, match=r"missing method\(s\) read\(\), describe\(\)"):
        reg.get("reader", "incomplete")
    with pytest.raises(errors.PluginLoadError, match="name attribute is 'good'"):
        reg.get("reader", "misnamed")
    statuses = {r.name: r.status for r in reg.records("reader")}
    assert statuses == {"good": "loaded", "incomplete": "broken", "misnamed": "broken", "syntax": "broken"}
    assert reg.get("reader", "good") is good  # cached, unaffected by the broken ones


def test_duplicate_names_across_distributions_are_an_error(site):
    make_dist(site, "rwtest-a", "1.0", {"rwtest_a": GOOD}, {"rwsdk.readers": {"good": "rwtest_a:Reader"}})
    make_dist(site, "rwtest-b", "2.0", {"rwtest_b": GOOD}, {"rwsdk.readers": {"good": "rwtest_b:Reader"}})
    reg = Registry(paths=[str(site)])
    rec = reg.record("reader", "good")
    assert rec.status == "duplicate" and "rwtest-a 1.0" in rec.error and "rwtest-b 2.0" in rec.error
    with pytest.raises(errors.DuplicatePluginError):
        reg.get("reader", "good")
    assert reg.names("reader") == []


def test_unknown_plugin_and_kind(site):
    make_dist(site, "rwtest-good", "1.0", {"rwtest_good": GOOD}, {"rwsdk.readers": {"good": "rwtest_good:Reader"}})
    reg = Registry(paths=[str(site)])
    with pytest.raises(errors.PluginNotFoundError, match=r"available: good"):
        reg.get("reader", "hot4d")
    with pytest.raises(errors.ValidationError, match="plugin kind"):
        reg.names("robot")


def test_factory_exceptions_are_recorded_with_their_reason(site):
    src = "def make():\n    raise RuntimeError('model file missing')\n"
    make_dist(site, "rwtest-f", "0.1", {"rwtest_f": src}, {"rwsdk.embodiments": {"arm": "rwtest_f:make"}})
    reg = Registry(paths=[str(site)])
    with pytest.raises(errors.PluginLoadError, match="model file missing"):
        reg.get("embodiment", "arm")
    assert reg.record("embodiment", "arm").status == "broken"


def test_installed_first_party_native_reader_is_found():
    from rwsdk.plugins import default_registry

    rec = [r for r in default_registry().records("reader") if r.name == "native"]
    assert rec and rec[0].status == "loaded" and rec[0].distribution == "rwsdk"


CAPABLE = """
class Sim:
    name = "sim"
    capabilities = frozenset({"render", "state"})
    def replay(self, embodiment, trajectory, demo=None, **options): return {}
    def render(self, embodiment, trajectory, demo, out, **options): return out, {}
    def get_state(self): return 0
    def set_state(self, state): pass


class Claims(Sim):
    name = "claims"
    capabilities = frozenset({"render", "state", "fk"})  # fk needs tcp_pose(), which it lacks


class Letters(Sim):
    name = "letters"
    capabilities = "render"  # a string, not a set: would read as r, e, n, d, e, r
"""


def test_declared_capabilities_are_verified_once_at_load(site):
    from rwsdk.plugins import has_capability

    make_dist(
        site,
        "rwtest-sims",
        "0.1.0",
        {"rwtest_sims": CAPABLE},
        {"rwsdk.simulators": {"sim": "rwtest_sims:Sim", "claims": "rwtest_sims:Claims", "letters": "rwtest_sims:Letters"}},
    )
    reg = Registry(paths=[str(site)])
    sim = reg.get("simulator", "sim")
    assert has_capability(sim, "render") and not has_capability(sim, "fk")
    with pytest.raises(errors.PluginLoadError, match=r"declares capability 'fk' without tcp_pose\(\)"):
        reg.get("simulator", "claims")
    with pytest.raises(errors.PluginLoadError, match="a frozenset of capability names"):
        reg.get("simulator", "letters")
    assert {r.name: r.status for r in reg.records("simulator")} == {"claims": "broken", "letters": "broken", "sim": "loaded"}
    with pytest.raises(errors.ValidationError, match="capability: expected one of"):
        has_capability(sim, "rendr")  # a typo in the caller is an error, never a silent False


def test_first_party_embodiments_list_their_declared_capabilities():
    import rwsdk

    for name, has, lacks in [("panda", "retime", "frame_kinematics"), ("allegro-right", "posed_model", "retime")]:
        emb = rwsdk.get_embodiment(name)
        assert emb.info()["capabilities"] == sorted(emb.capabilities)
        assert has in emb.capabilities and lacks not in emb.capabilities
