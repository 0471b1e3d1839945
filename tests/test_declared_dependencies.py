"""Every distribution declares what its package imports.

The root ``pyproject.toml`` and every ``pyproject.toml`` under ``plugins/`` and ``embodiments/`` are read; the
``.py`` files of the package(s) each one ships are scanned with :mod:`ast` for ``import`` statements (module level
and inside functions; ``if TYPE_CHECKING:`` blocks are skipped, they never run). Each imported top-level name is
mapped to the distribution(s) providing it with :func:`importlib.metadata.packages_distributions` (plus the
``cmeel.prefix`` site-packages of the cmeel wheels such as ``pin`` and ``coal``, which that function does not see).
An import is honest when one of those distributions is a requirement of the importing distribution: in
``dependencies``, in one of its extras, or in an extra it requests of a requirement (``rwsdk[robotics]``).

A second check keeps plugins off each other's private helpers: an import of another first-party package may name
neither a module nor an attribute that starts with ``_``.
"""

from __future__ import annotations

import ast
import re
import sys
import tomllib
from dataclasses import dataclass
from functools import cache
from importlib import metadata
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]
PYPROJECTS = sorted([ROOT / "pyproject.toml", *ROOT.glob("plugins/*/pyproject.toml"), *ROOT.glob("embodiments/*/pyproject.toml")])
_CMEEL = re.compile(r"^cmeel\.prefix/lib/python[\d.]+/site-packages/([A-Za-z_][A-Za-z0-9_]*)(/|\.cpython|\.abi3|\.so|\.py$)")
# Files run by another interpreter: the MediaPipe worker runs in the isolated environment built from
# rwsdk_mediapipe.pins.PINS (numpy 1, mediapipe), never in rwsdk's. Its imports are checked against those pins,
# through the import name -> distribution table of that environment (it is not installed here to ask).
ISOLATED = {
    "plugins/rwsdk-mediapipe/rwsdk_mediapipe/_worker.py": (
        "plugins/rwsdk-mediapipe/rwsdk_mediapipe/pins.py",
        {"cv2": "opencv-python-headless", "mediapipe": "mediapipe", "numpy": "numpy"},
    ),
    # The LeRobot check runs in the Python 3.12 environment of rwsdk_export.lerobot_env.PINS (lerobot 0.6.1).
    "plugins/rwsdk-export/rwsdk_export/lerobot_worker.py": (
        "plugins/rwsdk-export/rwsdk_export/lerobot_env.py",
        {"lerobot": "lerobot", "numpy": "numpy"},
    ),
}


@dataclass(frozen=True)
class Import:
    """One ``import`` statement: the file and line, the dotted module and the names taken from it."""

    file: Path
    line: int
    module: str
    names: tuple[str, ...]


@dataclass(frozen=True)
class Dist:
    """A first-party distribution: its name, the folder of its pyproject, its top-level packages and its requirements."""

    name: str
    folder: Path
    packages: tuple[str, ...]
    requirements: tuple[Requirement, ...]

    def files(self) -> list[Path]:
        """The ``.py`` files of the packages this distribution ships."""
        return sorted(f for pkg in self.packages for f in (self.folder / pkg).rglob("*.py"))


def _shown(path: Path) -> str:
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)


def _read_dist(pyproject: Path) -> Dist:
    data = tomllib.loads(pyproject.read_text())
    project = data["project"]
    includes = data["tool"]["setuptools"]["packages"]["find"]["include"]
    folder = pyproject.parent
    packages = tuple(sorted({p.rstrip("*") for p in includes if (folder / p.rstrip("*") / "__init__.py").is_file()}))
    reqs = [Requirement(r) for r in project.get("dependencies", [])]
    for extra in project.get("optional-dependencies", {}).values():
        reqs.extend(Requirement(r) for r in extra)
    return Dist(canonicalize_name(project["name"]), folder, packages, tuple(reqs))


DISTS = {d.name: d for d in map(_read_dist, PYPROJECTS)}
FIRST_PARTY = {pkg: d.name for d in DISTS.values() for pkg in d.packages}


@cache
def providers() -> dict[str, frozenset[str]]:
    """Top-level import name -> canonical names of the installed distributions that provide it."""
    out: dict[str, set[str]] = {}
    for name, dists in metadata.packages_distributions().items():
        out.setdefault(name, set()).update(canonicalize_name(d) for d in dists)
    for dist in metadata.distributions():
        for f in dist.files or ():
            m = _CMEEL.match(str(f))
            if m:
                out.setdefault(m.group(1), set()).add(canonicalize_name(dist.metadata["Name"]))
    return {k: frozenset(v) for k, v in out.items()}


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def imports_of(path: Path) -> list[Import]:
    """The absolute imports of ``path`` that run (not under ``if TYPE_CHECKING:``)."""
    found: list[Import] = []

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.extend(Import(path, node.lineno, a.name, ()) for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append(Import(path, node.lineno, node.module, tuple(a.name for a in node.names)))
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text(), filename=str(path)))
    return found


def declared(dist: Dist) -> set[str]:
    """Canonical names this distribution declares: its requirements and the extras it asks of first-party ones."""
    names = {canonicalize_name(r.name) for r in dist.requirements}
    for r in dist.requirements:
        owner = DISTS.get(canonicalize_name(r.name))
        if owner is None or not r.extras:
            continue
        extras = tomllib.loads((owner.folder / "pyproject.toml").read_text())["project"].get("optional-dependencies", {})
        names.update(canonicalize_name(Requirement(x).name) for e in r.extras for x in extras.get(e, []))
    return names


def undeclared_imports(dist: Dist) -> list[str]:
    """``file:line: import X (distribution Y) not declared`` for every import ``dist`` does not declare."""
    own = set(dist.packages)
    have = declared(dist)
    problems = []
    for f in dist.files():
        if _shown(f) in ISOLATED:
            continue
        for imp in imports_of(f):
            top = imp.module.split(".", 1)[0]
            if top in own or top in sys.stdlib_module_names or top == "__future__":
                continue
            where = f"{_shown(f)}:{imp.line}: import {imp.module}"
            if top in FIRST_PARTY:
                provided = frozenset({FIRST_PARTY[top]})
            else:
                provided = providers().get(top, frozenset())
            if not provided:
                problems.append(f"{where}: no installed distribution provides {top!r}")
            elif not provided & have:
                problems.append(f"{where}: provided by {', '.join(sorted(provided))}, which {dist.name} does not declare")
    return problems


@cache
def public_names(package: str) -> frozenset[str]:
    """The ``__all__`` of first-party plugin package ``package`` (read from its ``__init__.py``, not imported)."""
    init = DISTS[FIRST_PARTY[package]].folder / package / "__init__.py"
    for node in ast.parse(init.read_text()).body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets):
            return frozenset(ast.literal_eval(node.value))
    return frozenset()


def private_reaches(dist: Dist) -> list[str]:
    """Imports of another first-party *plugin* package that take anything but a name of its ``__all__``.

    What one plugin needs of another is a public name of its owner: ``from rwsdk_mujoco import gripper_file``,
    not ``from rwsdk_mujoco.gripper_mjcf import gripper_file`` (a module is not a public surface) nor a ``_name``.
    The core ``rwsdk`` is left out: its public surface is larger than its ``__all__`` today.
    """
    problems = []
    for f in dist.files():
        for imp in imports_of(f):
            top = imp.module.split(".", 1)[0]
            if top not in FIRST_PARTY or top in dist.packages or top == "rwsdk":
                continue
            outside = imp.module != top or not imp.names or not set(imp.names) <= public_names(top)
            if outside:
                taken = f"from {imp.module} import {', '.join(imp.names)}" if imp.names else f"import {imp.module}"
                problems.append(f"{_shown(f)}:{imp.line}: {taken} (public: {', '.join(sorted(public_names(top)))})")
    return problems


def isolated_problems() -> list[str]:
    """Imports of the files in :data:`ISOLATED` that the pins of their environment do not provide."""
    problems = []
    for rel, (pins_file, names) in ISOLATED.items():
        tree = ast.parse((ROOT / pins_file).read_text())
        pins = next(
            ast.literal_eval(n.value)
            for n in tree.body
            if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name) and n.target.id == "PINS"
        )
        pinned = {canonicalize_name(Requirement(p).name) for p in pins}
        for imp in imports_of(ROOT / rel):
            top = imp.module.split(".", 1)[0]
            if top in sys.stdlib_module_names:
                continue
            dist = names.get(top)
            if dist is None or canonicalize_name(dist) not in pinned:
                problems.append(f"{rel}:{imp.line}: import {imp.module}: not provided by the pins of {pins_file}")
    return problems


def test_every_pyproject_is_found() -> None:
    assert {"rwsdk", "rwsdk-arms", "rwsdk-hands", "rwsdk-humanoids", "rwsdk-mujoco", "rwsdk-export"} <= set(DISTS)
    for d in DISTS.values():
        assert d.packages, f"{d.name}: no package found in {d.folder}"
        assert d.files(), f"{d.name}: no .py files"


@pytest.mark.parametrize("name", sorted(DISTS))
def test_imports_are_declared(name: str) -> None:
    problems = undeclared_imports(DISTS[name])
    assert not problems, f"{name} imports what it does not declare:\n" + "\n".join(problems)


@pytest.mark.parametrize("name", sorted(DISTS))
def test_no_private_helper_of_another_distribution(name: str) -> None:
    problems = private_reaches(DISTS[name])
    assert not problems, f"{name} reaches into another distribution's private names:\n" + "\n".join(problems)


def test_isolated_worker_imports_are_pinned() -> None:
    problems = isolated_problems()
    assert not problems, "\n".join(problems)


def test_the_scan_catches_an_undeclared_import(tmp_path: Path) -> None:
    pkg = tmp_path / "demo_pkg"
    pkg.mkdir()
    code = "import numpy\nfrom rwsdk_mujoco.gripper_mjcf import gripper_file\nfrom rwsdk_mujoco import MujocoSimulator\n"
    (pkg / "__init__.py").write_text(code + "\ndef f():\n    import scipy.linalg\n")
    dist = Dist("demo-pkg", tmp_path, ("demo_pkg",), (Requirement("numpy>=2"),))
    problems = undeclared_imports(dist)
    assert len(problems) == 3, problems
    assert "rwsdk_mujoco" in problems[0] and "rwsdk-mujoco" in problems[0]
    assert "scipy" in problems[2]
    reaches = private_reaches(dist)
    assert len(reaches) == 1 and "gripper_mjcf" in reaches[0], reaches


def test_type_checking_imports_are_not_runtime_dependencies(tmp_path: Path) -> None:
    pkg = tmp_path / "demo_pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import scipy\n")
    assert undeclared_imports(Dist("demo-pkg", tmp_path, ("demo_pkg",), ())) == []


def missing_dependency_hints(dist: Dist) -> list[tuple[str, int, str, str]]:
    """``(file, line, distribution, extra)`` of every ``MissingDependencyError(...)`` with literal arguments."""
    found = []
    for f in dist.files():
        for node in ast.walk(ast.parse(f.read_text())):
            if not (isinstance(node, ast.Call) and getattr(node.func, "id", None) == "MissingDependencyError"):
                continue
            args = dict(zip(("module", "extra", "distribution"), node.args, strict=False))
            args.update({k.arg: k.value for k in node.keywords if k.arg})
            extra, owner = args.get("extra"), args.get("distribution", ast.Constant("rwsdk"))
            if isinstance(extra, ast.Constant) and isinstance(owner, ast.Constant):
                found.append((_shown(f), node.lineno, canonicalize_name(owner.value), extra.value))
    return found


def wrong_extras(dist: Dist) -> list[str]:
    """Every ``MissingDependencyError`` of ``dist`` whose ``pip install 'owner[extra]'`` names no existing extra."""
    problems = []
    for where, line, owner, extra in missing_dependency_hints(dist):
        if owner not in DISTS:
            problems.append(f"{where}:{line}: names {owner}, not a first-party distribution")
            continue
        extras = tomllib.loads((DISTS[owner].folder / "pyproject.toml").read_text())["project"].get("optional-dependencies", {})
        if extra not in extras:
            have = ", ".join(extras)
            problems.append(f"{where}:{line}: pip install '{owner}[{extra}]': {owner} has no extra {extra!r} ({have})")
    return problems


@pytest.mark.parametrize("name", sorted(DISTS))
def test_missing_dependency_errors_name_an_extra_that_exists(name: str) -> None:
    """``pip install 'dist[extra]'`` in an error message must be a command that installs something."""
    problems = wrong_extras(DISTS[name])
    assert not problems, "\n".join(problems)


def test_a_made_up_extra_is_caught(tmp_path: Path) -> None:
    pkg = tmp_path / "demo_pkg"
    pkg.mkdir()
    code = (
        "from rwsdk.errors import MissingDependencyError\n"
        "def f():\n"
        "    raise MissingDependencyError('h5py', 'hdf5', 'rwsdk-export')\n"
        "def g():\n"
        "    raise MissingDependencyError(module='mujoco', extra='sim', distribution='rwsdk-hands')\n"
        "def h():\n"
        "    raise MissingDependencyError('numba', 'robotics')\n"
    )
    (pkg / "__init__.py").write_text(code)
    problems = wrong_extras(Dist("demo-pkg", tmp_path, ("demo_pkg",), ()))
    assert len(problems) == 1 and "rwsdk-hands[sim]" in problems[0], problems
