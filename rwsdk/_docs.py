"""``python -m rwsdk._docs [OUT]``: the HTML API reference of rwsdk's public surface, from its docstrings.

The public surface is :data:`PUBLIC_MODULES`: ``rwsdk`` (the names of its ``__all__``) and
``rwsdk.plugins.protocols`` (the protocol of each plugin kind). pdoc (the ``docs`` extra) renders them into
``OUT`` (default ``docs/api/``, build output that git ignores). The build fails, listing each problem, when

* pdoc warns (a name of ``__all__`` that does not resolve, an annotation it cannot evaluate, ...), or
* a docstring of a documented object holds a Sphinx-style cross-reference (``:func:`name```, ``:class:``,
  ``:mod:``, ``:meth:``, ``:attr:``, ``:data:``, ``:exc:``, ``:obj:``) that names nothing importable: pdoc
  itself leaves such a reference as plain code, silently.

A reference resolves as written (``rwsdk.embodiments.model_source.resolve``, importing the longest module
prefix), else relative to the class and the module the docstring belongs to (``canonicalize``, ``.save``).
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

from rwsdk.errors import MissingDependencyError

PUBLIC_MODULES = ("rwsdk", "rwsdk.plugins.protocols")
"""The modules the reference documents."""

DEFAULT_OUT = Path(__file__).resolve().parents[1] / "docs" / "api"
_ROLE = re.compile(r":(?:py:)?(?:func|class|mod|meth|attr|data|exc|obj|const):`([^`]+)`")


def _pdoc() -> Any:
    try:
        import pdoc
        import pdoc.doc
        import pdoc.render
    except ModuleNotFoundError as exc:
        if exc.name != "pdoc":
            raise
        raise MissingDependencyError("pdoc", "docs") from exc
    return pdoc


def _materialize_all(module: ModuleType) -> None:
    """Put every name of ``module.__all__`` into its namespace (pdoc looks there; lazy ``__getattr__`` names are not)."""
    for name in getattr(module, "__all__", ()):
        if name not in vars(module):
            setattr(module, name, getattr(module, name))


def _resolve_dotted(path: str) -> bool:
    """Whether ``a.b.c`` names a module or an attribute reachable from the longest importable module prefix."""
    parts = path.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj: Any = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        try:
            for attr in parts[cut:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return False
        return True
    return False


def resolves(target: str, modulename: str, qualname: str) -> bool:
    """Whether cross-reference ``target`` (the text of ``:role:`target```) names something, seen from an object.

    ``modulename`` and ``qualname`` locate the docstring (``qualname`` empty for a module docstring).
    """
    name = target.split("<")[-1].rstrip(">").strip() if "<" in target else target.strip()
    name = name.lstrip("~").rstrip("()")
    if name.startswith("."):
        name = name.lstrip(".")
    scopes = [modulename]
    owner = qualname.split(".") if qualname else []
    while owner:
        scopes.insert(0, f"{modulename}.{'.'.join(owner)}")
        owner.pop()
    return _resolve_dotted(name) or any(_resolve_dotted(f"{scope}.{name}") for scope in scopes)


def _documented(pdoc: Any, module: Any) -> Iterator[Any]:
    """The module's doc object and every member it documents (classes recursively)."""
    yield module
    stack = list(module.members.values())
    while stack:
        doc = stack.pop()
        if isinstance(doc, pdoc.doc.Module):
            continue
        yield doc
        if isinstance(doc, pdoc.doc.Class):
            stack.extend(m for m in doc.members.values() if m.taken_from[0] == doc.taken_from[0])


def broken_references(pdoc: Any, modules: Sequence[str]) -> list[str]:
    """``module.qualname: :role:`target``` for every cross-reference of a documented docstring that resolves to nothing."""
    problems = []
    seen: set[tuple[str, str]] = set()
    for name in modules:
        for doc in _documented(pdoc, pdoc.doc.Module(importlib.import_module(name))):
            where = doc.taken_from
            if where in seen:
                continue
            seen.add(where)
            for m in _ROLE.finditer(doc.docstring or ""):
                if not resolves(m.group(1), where[0], where[1]):
                    problems.append(f"{'.'.join(x for x in where if x)}: {m.group(0)} names nothing importable")
    return sorted(set(problems))


def build(out: Path, modules: Sequence[str] = PUBLIC_MODULES) -> list[str]:
    """Render the reference of ``modules`` into ``out``; the problems found (empty: a clean build).

    Raises:
        MissingDependencyError: pdoc is not installed (``pip install 'rwsdk[docs]'``).
    """
    pdoc = _pdoc()
    for name in modules:
        _materialize_all(importlib.import_module(name))
    pdoc.render.configure(docformat="google", show_source=False, search=True)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pdoc.pdoc(*modules, output_directory=Path(out))
        problems = broken_references(pdoc, modules)
    return [f"pdoc: {w.category.__name__}: {w.message}" for w in caught] + problems


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rwsdk._docs", description="Build the HTML API reference (pdoc).")
    parser.add_argument("out", nargs="?", type=Path, default=DEFAULT_OUT, help=f"output directory (default {DEFAULT_OUT})")
    args = parser.parse_args(argv)
    problems = build(args.out)
    for p in problems:
        print(f"rwsdk._docs: {p}", file=sys.stderr)
    if problems:
        print(f"rwsdk._docs: {len(problems)} problem(s); the reference in {args.out} is incomplete", file=sys.stderr)
        return 1
    print(f"wrote {args.out / 'index.html'} ({', '.join(PUBLIC_MODULES)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
