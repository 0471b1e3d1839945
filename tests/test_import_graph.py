"""The core's import graph has no cycles and no edge into a plugin package.

What counts as an edge (read from the source with :mod:`ast`, nothing is imported):

- Every ``import`` / ``from ... import`` statement of a module under ``rwsdk/``, at module level and
  inside functions, methods and classes ("a function-level import is a loop all the same"), plus
  ``importlib.import_module("literal")`` calls. Statements inside an ``if TYPE_CHECKING:`` block (its
  body, not its ``else``) are left out of the cycle check: they never run.
- Relative imports are resolved against the importing module's package (``__init__.py`` is its own
  package).
- ``import a.b.c`` and ``from a.b.c import x`` are an edge to the module ``a.b.c`` (its
  ``__init__.py`` when it is a package). ``from a.b import c`` where ``c`` is a submodule is an edge to
  ``a.b.c`` instead (the names imported that are not submodules add the edge to ``a.b``).
- Importing ``a.b.c`` also runs the ``__init__`` of ``a`` and ``a.b``, but that is *not* an edge:
  otherwise every ``rwsdk.x`` importing ``rwsdk.core.demo`` would close a loop through ``rwsdk/__init__.py``'s
  re-exports. Python finishes a parent package's ``__init__`` before the child module runs only when the
  child does not import the parent's re-exported names, so a module that writes ``from rwsdk import X``
  (or ``from rwsdk.core import X`` inside ``rwsdk.core``) *is* an edge to that ``__init__`` and is
  reported when it closes a loop.

A cycle is a strongly connected component with more than one module, or a module importing itself.
The plugin check covers every import statement, ``TYPE_CHECKING`` blocks included (a type-only import
of a plugin still makes the core depend on it); plugin packages are the top-level packages of the
distributions under ``plugins/`` and ``embodiments/``, read from their ``pyproject.toml``
(``[tool.setuptools.packages.find] include``) and from the package directories they hold.
``rwsdk/templates/*.tmpl`` are text, not modules: only ``.py`` files are read.
"""

from __future__ import annotations

import ast
import itertools
import tomllib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "rwsdk"


@dataclass(frozen=True)
class Import:
    """One import edge: ``source`` module imports ``target`` (a dotted name) at ``line``."""

    source: str
    target: str
    line: int
    type_checking: bool


def module_name(path: Path, root: Path = ROOT) -> str:
    """Dotted module name of a ``.py`` file under ``root`` (``pkg/__init__.py`` -> ``pkg``)."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def core_modules() -> dict[str, Path]:
    """Every module of ``rwsdk/`` by dotted name (``.py`` files only)."""
    return {module_name(p): p for p in sorted(CORE.rglob("*.py")) if "__pycache__" not in p.parts}


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _walk(node: ast.AST, type_checking: bool = False) -> Iterator[tuple[ast.AST, bool]]:
    """Every node below ``node`` with whether it sits in an ``if TYPE_CHECKING:`` body."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.If) and _is_type_checking(child.test):
            for stmt in child.body:
                yield stmt, True
                yield from _walk(stmt, True)
            for stmt in child.orelse:
                yield stmt, type_checking
                yield from _walk(stmt, type_checking)
            continue
        yield child, type_checking
        yield from _walk(child, type_checking)


def _package_of(name: str, path: Path) -> str:
    return name if path.name == "__init__.py" else name.rpartition(".")[0]


def _resolve_relative(name: str, path: Path, level: int, module: str | None) -> str:
    base = _package_of(name, path).split(".")
    if level > 1:
        base = base[: len(base) - (level - 1)]
    return ".".join([*base, module] if module else base)


def imports_of(name: str, path: Path, modules: dict[str, Path] | set[str]) -> list[Import]:
    """The imports of one module, ``from X import sub`` resolved to ``X.sub`` when ``sub`` is a module."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    out: list[Import] = []
    for node, tc in _walk(tree):
        if isinstance(node, ast.Import):
            out += [Import(name, alias.name, node.lineno, tc) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _resolve_relative(name, path, node.level, node.module) if node.level else str(node.module)
            names_base = False
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                if sub in modules:
                    out.append(Import(name, sub, node.lineno, tc))
                else:
                    names_base = True
            if names_base:
                out.append(Import(name, base, node.lineno, tc))
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute | ast.Name)
            and (node.func.attr if isinstance(node.func, ast.Attribute) else node.func.id) == "import_module"
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
        ):
            out.append(Import(name, node.args[0].value, node.lineno, tc))
    return out


def _deepest_module(target: str, modules: dict[str, Path] | set[str]) -> str | None:
    parts = target.split(".")
    for n in range(len(parts), 0, -1):
        if ".".join(parts[:n]) in modules:
            return ".".join(parts[:n])
    return None


def import_graph(modules: dict[str, Path]) -> nx.DiGraph:
    """Directed graph among the given modules; each edge keeps the line numbers of its imports."""
    graph = nx.DiGraph()
    graph.add_nodes_from(modules)
    for name, path in modules.items():
        for imp in imports_of(name, path, modules):
            target = _deepest_module(imp.target, modules)
            if target is None or imp.type_checking:
                continue
            if graph.has_edge(name, target):
                graph.edges[name, target]["lines"].append(imp.line)
            else:
                graph.add_edge(name, target, lines=[imp.line])
    return graph


def cycles(graph: nx.DiGraph) -> list[list[str]]:
    """One shortest closed path per strongly connected component of > 1 module, and every self-loop."""
    out = [[n, n] for n in sorted(nx.nodes_with_selfloops(graph))]
    for scc in sorted(sorted(c) for c in nx.strongly_connected_components(graph) if len(c) > 1):
        sub = graph.subgraph(scc)
        start = scc[0]
        back = min((p for p in sub.predecessors(start)), key=lambda p: nx.shortest_path_length(sub, start, p))
        path = nx.shortest_path(sub, start, back)
        out.append([*path, start])
        if len(scc) > len(path):
            out[-1].append(f"(component of {len(scc)} modules: {', '.join(scc)})")
    return out


def describe(cycle: list[str], graph: nx.DiGraph, modules: dict[str, Path], root: Path = ROOT) -> str:
    """``a (a.py:12) -> b (b.py:3) -> a`` with the line of each import."""
    steps = [m for m in cycle if not m.startswith("(")]
    parts = []
    for a, b in itertools.pairwise(steps):
        rel = modules[a].relative_to(root)
        parts.append(f"{a} ({rel}:{','.join(map(str, graph.edges[a, b]['lines']))})")
    return " -> ".join([*parts, steps[-1]]) + "".join(f" {m}" for m in cycle if m.startswith("("))


def plugin_packages() -> dict[str, Path]:
    """Top-level import package of every distribution under ``plugins/`` and ``embodiments/`` -> its pyproject."""
    found: dict[str, Path] = {}
    for pyproject in sorted([*ROOT.glob("plugins/*/pyproject.toml"), *ROOT.glob("embodiments/*/pyproject.toml")]):
        dist = pyproject.parent
        setuptools = tomllib.loads(pyproject.read_text(encoding="utf-8")).get("tool", {}).get("setuptools", {})
        packages = setuptools.get("packages", [])
        listed = packages.get("find", {}).get("include", []) if isinstance(packages, dict) else packages
        for pattern in listed:
            found[pattern.rstrip("*").rstrip(".").split(".")[0]] = pyproject
        for init in dist.glob("*/__init__.py"):
            found[init.parent.name] = pyproject
    return found


# --- the checks ------------------------------------------------------------------------------


def test_core_import_graph_has_no_cycles() -> None:
    modules = core_modules()
    graph = import_graph(modules)
    found = [describe(c, graph, modules) for c in cycles(graph)]
    assert not found, f"{len(found)} import cycle(s) in rwsdk/ (move the shared piece down a floor):\n" + "\n".join(found)


def test_core_imports_no_plugin_package() -> None:
    plugins = plugin_packages()
    modules = core_modules()
    offending = []
    for name, path in modules.items():
        for imp in imports_of(name, path, modules):
            top = imp.target.split(".")[0]
            if top in plugins:
                offending.append(f"{path.relative_to(ROOT)}:{imp.line} imports {imp.target} ({plugins[top].parent.name})")
    assert not offending, "rwsdk/ must reach plugins through the registry only:\n" + "\n".join(offending)


# --- the checker itself finds what it must (on a small package written to tmp_path) ----------


def _package(tmp_path: Path, files: dict[str, str]) -> dict[str, Path]:
    for rel, text in files.items():
        p = tmp_path / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return {module_name(p, tmp_path): p for p in sorted(tmp_path.rglob("*.py"))}


def test_checker_finds_function_level_and_relative_cycles(tmp_path: Path) -> None:
    modules = _package(
        tmp_path,
        {
            "pkg/__init__.py": "from pkg.a import f\n",
            "pkg/a.py": "def f():\n    from . import b\n",
            "pkg/b.py": "from .sub import c\n",
            "pkg/sub/__init__.py": "",
            "pkg/sub/c.py": "import pkg.a\n",
            "pkg/d.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg import e\n",
            "pkg/e.py": "import pkg.d\n",
            "pkg/self.py": "import importlib\nimportlib.import_module('pkg.self')\n",
        },
    )
    graph = import_graph(modules)
    found = cycles(graph)
    assert ["pkg.self", "pkg.self"] in found
    assert ["pkg.a", "pkg.b", "pkg.sub.c", "pkg.a"] in found
    assert len(found) == 2, found  # d <-> e closes only through TYPE_CHECKING; __init__ -> a is a re-export
    assert describe(["pkg.a", "pkg.b", "pkg.sub.c", "pkg.a"], graph, modules, tmp_path).startswith("pkg.a (pkg/a.py:2) -> pkg.b")


def test_checker_counts_an_import_of_the_parent_init(tmp_path: Path) -> None:
    modules = _package(tmp_path, {"pkg/__init__.py": "from pkg.a import X\n", "pkg/a.py": "from pkg import Y\nX = 1\n"})
    assert cycles(import_graph(modules)) == [["pkg", "pkg.a", "pkg"]]


@pytest.mark.parametrize("package", ["rwsdk_arms", "rwsdk_export", "rwsdk_viewer", "rwsdk_readers"])
def test_plugin_packages_are_discovered(package: str) -> None:
    assert package in plugin_packages()
