"""Model wheels: every robot's wheel has one documented way in, and the fetch cache is used only when complete.

The fetch itself needs a package index; tests/test_plain_pip.py runs it for real (robosuite, in a fresh venv).
"""

from __future__ import annotations

import json
import sys
import tomllib
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

from rwsdk.embodiments import model_cache
from rwsdk.embodiments.model_cache import FETCHED, MARKER, ModelFetchError, cached_distribution, fetch, wheel_dir
from rwsdk.embodiments.model_source import distribution, install_hint, models_extra
from rwsdk.errors import MissingDependencyError, ValidationError

ROOT = Path(__file__).resolve().parents[1]


def _wheels(node: object) -> set[str]:
    if isinstance(node, dict):
        found = {node["wheel"]} if isinstance(node.get("wheel"), str) else set()
        return found.union(*(_wheels(v) for v in node.values()))
    if isinstance(node, list):
        return set().union(*(_wheels(v) for v in node))
    return set()


def spec_wheels() -> set[str]:
    """Every ``wheel = ...`` of every first-party robot spec."""
    specs = sorted(ROOT.glob("embodiments/*/rwsdk_*/robots/*/spec.toml"))
    assert specs, "no robot specs found"
    return {canonicalize_name(w) for s in specs for w in _wheels(tomllib.loads(s.read_text()))}


def pyproject_extra(name: str) -> set[str]:
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    return {canonicalize_name(Requirement(r).name) for r in extras[name]}


def test_every_robot_wheel_is_in_the_models_extra_or_fetched() -> None:
    wheels = spec_wheels()
    assert {"robosuite", "example-robot-data"} <= wheels
    missing = wheels - pyproject_extra("models") - set(FETCHED)
    assert not missing, f"robot specs name wheels neither in rwsdk[models] nor fetchable: {sorted(missing)}"


def test_a_fetched_wheel_is_not_in_the_models_extra() -> None:
    """A fetched wheel's declared dependencies break the stack: pip must never be asked to resolve them."""
    assert not set(FETCHED) & pyproject_extra("models")


def test_the_installed_metadata_agrees_with_pyproject() -> None:
    assert models_extra() == pyproject_extra("models")


def test_fetched_pins_are_those_of_the_nodeps_lock() -> None:
    lock = [Requirement(line) for line in (ROOT / "requirements-nodeps.lock").read_text().splitlines() if line and line[0] != "#"]
    pins = {canonicalize_name(r.name): str(r.specifier) for r in lock}
    for w in FETCHED.values():
        assert pins.get(w.name) == f"=={w.version}", f"{w.name}: fetched {w.version}, requirements-nodeps.lock {pins.get(w.name)}"
        assert len(w.sha256) == 64 and int(w.sha256, 16) >= 0


def test_install_hints_name_what_works() -> None:
    assert install_hint("robosuite").startswith("rwsdk models fetch robosuite (the robosuite 1.5.2 wheel")
    assert install_hint("robosuite-models") == "pip install 'rwsdk[models]'"
    assert install_hint("example-robot-data") == "pip install 'rwsdk[models]'"
    assert install_hint("some-vendor-models") == "pip install some-vendor-models"


def test_a_missing_wheel_names_its_command() -> None:
    with pytest.raises(MissingDependencyError, match=r"'no-such-model-wheel' wheel, which is not installed: pip install no-such"):
        distribution("no-such-model-wheel")


@pytest.fixture
def home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A fresh home directory: an empty model cache."""
    monkeypatch.setenv("HOME", str(tmp_path))
    assert model_cache.cache_dir() == tmp_path / ".cache" / "rwsdk" / "models"
    return tmp_path


def _unpacked(wheel: model_cache.FetchedWheel, version: str, marker: dict | None) -> Path:
    """A cache directory laid out as pip --target leaves it: ``<name>-<version>.dist-info/METADATA`` and a file."""
    d = wheel_dir(wheel)
    info = d / f"{wheel.name.replace('-', '_')}-{version}.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {wheel.name}\nVersion: {version}\n")
    if marker is not None:
        (d / MARKER).write_text(json.dumps(marker))
    return d


def test_the_cache_is_read_only_when_its_marker_matches_the_pin(home: Path) -> None:
    w = FETCHED["robosuite"]
    assert cached_distribution("robosuite") is None
    d = _unpacked(w, w.version, None)  # pip finished, the marker was never written: an interrupted fetch
    assert cached_distribution("robosuite") is None
    (d / MARKER).write_text(json.dumps({"name": w.name, "version": w.version, "sha256": "0" * 64}))
    assert cached_distribution("robosuite") is None  # another wheel file than the pinned one
    (d / MARKER).write_text(json.dumps({"name": w.name, "version": w.version, "sha256": w.sha256}))
    dist = cached_distribution("robosuite")
    assert dist is not None and dist.version == w.version
    assert Path(str(dist.locate_file(""))) == d
    assert model_cache.fetched_roots() == [d]
    assert cached_distribution("example-robot-data") is None  # installed by pip, never fetched


def test_fetch_refuses_an_unknown_wheel(home: Path) -> None:
    with pytest.raises(ValidationError, match="one of gymnasium-robotics, robosuite"):
        fetch("example-robot-data")


def test_a_failed_fetch_names_the_command_and_leaves_nothing(home: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A real pip run that cannot succeed (told to use no index): the error carries pip's own words."""
    w = FETCHED["gymnasium-robotics"]
    monkeypatch.setenv("PIP_NO_INDEX", "1")
    with pytest.raises(ModelFetchError, match=r"exited with status [1-9]") as info:
        fetch(w.name)
    assert "gymnasium-robotics==1.4.2" in str(info.value) and "--require-hashes" in str(info.value)
    assert not wheel_dir(w).exists()
    assert [p.name for p in model_cache.cache_dir().iterdir()] == []
    with pytest.raises(ModelFetchError, match="No such file"):
        fetch(w.name, python=sys.executable + "-not-an-interpreter")
    assert [p.name for p in model_cache.cache_dir().iterdir()] == []


def test_rwsdk_models_lists_every_wheel_and_how_it_comes(capfd: pytest.CaptureFixture[str]) -> None:
    from rwsdk.cli.main import main

    assert main(["models", "--json"]) == 0
    rows = {r["name"]: r for r in json.loads(capfd.readouterr().out)["wheels"]}
    assert set(rows) == pyproject_extra("models") | set(FETCHED)
    for name, r in rows.items():
        assert r["provided_by"] == ("rwsdk models fetch" if name in FETCHED else "rwsdk[models]")
        if r["state"] == "missing":
            assert r["hint"] == install_hint(name) and r["root"] is None
        else:
            assert r["state"] in ("installed", "fetched") and Path(r["root"]).is_dir() and r["version"]
