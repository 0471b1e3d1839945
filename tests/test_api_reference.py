"""The API reference (``python -m rwsdk._docs``) builds from the docstrings with no broken reference."""

from __future__ import annotations

import re
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("pdoc", reason="pdoc (rwsdk[docs], pinned in requirements.lock) is not installed")

import rwsdk
import rwsdk.plugins.protocols as protocols
from rwsdk._docs import PUBLIC_MODULES, build, main, resolves


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[str], float]:
    out = tmp_path_factory.mktemp("api")
    t0 = time.perf_counter()
    problems = build(out)
    return out, problems, time.perf_counter() - t0


def test_the_reference_builds_without_problems(reference: tuple[Path, list[str], float]) -> None:
    _, problems, _ = reference
    assert problems == [], "\n".join(problems)
    assert PUBLIC_MODULES == ("rwsdk", "rwsdk.plugins.protocols")


def test_every_public_name_and_protocol_has_an_entry(reference: tuple[Path, list[str], float]) -> None:
    out, _, _ = reference
    ids = set(re.findall(r'id="([A-Za-z_][A-Za-z0-9_]*)"', (out / "rwsdk.html").read_text()))
    assert set(rwsdk.__all__) - ids == set()
    proto_ids = set(re.findall(r'id="([A-Za-z_][A-Za-z0-9_]*)"', (out / "rwsdk" / "plugins" / "protocols.html").read_text()))
    kinds = {cls.__name__ for cls in protocols.PROTOCOLS.values()}
    assert kinds and kinds <= proto_ids
    assert (out / "index.html").is_file()


def test_references_resolve_as_written_or_from_their_scope() -> None:
    assert resolves("rwsdk.embodiments.model_source.resolve", "rwsdk", "")
    assert resolves("~rwsdk.core.demo.HOIDemo", "rwsdk", "")
    assert resolves("canonicalize", "rwsdk", "")
    assert resolves("from_file", "rwsdk.kinematics.model", "RobotModel")
    assert resolves("RobotModel.from_file()", "rwsdk.kinematics.model", "RobotModel.fk")
    assert not resolves("from_file", "rwsdk.kinematics.model", "")
    assert not resolves("rwsdk.embodiments.model_source.no_such_function", "rwsdk", "")
    assert not resolves("no_such_module.x", "rwsdk", "")


def test_a_broken_reference_fails_the_build(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pkg = tmp_path / "src" / "rwsdk_docs_probe"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text(
        '"""A probe: :func:`real` resolves, :class:`Missing` does not."""\n\n'
        "__all__ = ['real']\n\n\n"
        'def real() -> int:\n    """Calls :func:`rwsdk.canonicalize` and :meth:`nowhere.at_all`."""\n    return 1\n'
    )
    monkeypatch.syspath_prepend(str(tmp_path / "src"))
    problems = build(tmp_path / "out", modules=("rwsdk_docs_probe",))
    assert problems == [
        "rwsdk_docs_probe.real: :meth:`nowhere.at_all` names nothing importable",
        "rwsdk_docs_probe: :class:`Missing` names nothing importable",
    ], problems
    sys.modules.pop("rwsdk_docs_probe", None)


def test_the_command_writes_the_reference(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([str(tmp_path / "api")]) == 0
    assert "index.html" in capsys.readouterr().out
    assert (tmp_path / "api" / "rwsdk.html").stat().st_size > 10_000
