"""Expanding an untrusted ``.xacro`` file with the ``xacro`` package, confined to its trust boundary.

A xacro from the internet is a program: it includes files (``xacro:include``, with any attribute order,
globs, ``$(find ...)`` or ``$(arg ...)`` in the name), reads YAML (``xacro.load_yaml``), reads environment
variables (``$(env ...)``, ``$(optenv ...)``) and evaluates Python expressions (``${...}``). xacro's own
expression guard refuses names that start with ``__`` but still exposes ``vars`` and ``type``, through which
an expression reaches ``os.system`` with the dunder names spelled as strings.

The trust boundary (docs/add_your_robot.md, "Trust model"): while a file is expanded, every file xacro opens
must be a regular file whose real path (symlinks resolved) lies inside one of the allowed folders (the
xacro's own folder and the package folders the caller names), and at most :data:`MAX_XACRO_BYTES` long; the
environment is not readable (``$(env)`` / ``$(optenv)`` are refused), ``vars`` / ``type`` are not in
the expression namespace, and every expression (``${...}`` and ``$(eval ...)``) is checked on its parsed AST
before xacro evaluates it (:func:`check_expression`: no lambdas, generators, ``:=``, attributes starting with
``_`` or reaching frames, no built-ins beyond :data:`SAFE_BUILTINS` in ``$(eval)``, whose namespace xacro leaves
open). Anything else is a :class:`~rwsdk.errors.FileFormatError` naming the file.

The guard works where xacro opens files (its module-level ``open``) and on xacro's own symbol tables,
restored afterwards; a lock keeps two expansions in one process from seeing each other's guard.
"""

from __future__ import annotations

import ast
import builtins
import io
import os
import stat
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from rwsdk.errors import FileFormatError, MissingDependencyError

MAX_XACRO_BYTES = 64 * 2**20
"""Largest file [bytes] a xacro expansion may open (an include, a YAML file)."""
REFLECTIVE = ("vars", "type")
"""Names removed from xacro's expression namespace: with them an expression reaches any Python object."""

SAFE_BUILTINS = frozenset(
    "abs all any bool dict divmod enumerate filter float frozenset int isinstance len list map max min ord pow range "
    "repr reversed round set slice sorted str sum tuple zip True False None".split()
)
"""The built-in names a ``$(eval ...)`` expression may use (xacro evaluates it with Python's real built-ins)."""
DENIED_ATTRS = frozenset(
    "format format_map mro gi_frame gi_code gi_yieldfrom cr_frame cr_code cr_await ag_frame ag_code f_back f_globals "
    "f_locals f_builtins f_code tb_frame tb_next".split()
)
"""Attribute names an expression may not use (with them it walks from any object to a module's globals)."""
_DENIED_NODES = (ast.Lambda, ast.GeneratorExp, ast.NamedExpr, ast.Yield, ast.YieldFrom, ast.Await)

_LOCK = threading.Lock()


def check_expression(expr: str, origin: Path, *, builtins_open: bool) -> None:
    """Refuse a xacro expression whose AST could leave the expression language (see the module docstring).

    ``builtins_open``: the expression is evaluated with Python's built-ins in reach (``$(eval ...)``): names
    that are built-ins must be in :data:`SAFE_BUILTINS`. A syntax error is left to xacro to report.

    Raises:
        FileFormatError: naming the refused construct and the expression.
    """
    try:
        tree = ast.parse(expr.strip(), mode="eval")
    except (SyntaxError, ValueError):
        return
    shown = expr if len(expr) <= 120 else expr[:117] + "..."
    for node in ast.walk(tree):
        bad = None
        if isinstance(node, _DENIED_NODES):
            bad = f"a {type(node).__name__}"
        elif isinstance(node, ast.Attribute) and (node.attr.startswith("_") or node.attr in DENIED_ATTRS):
            bad = f"the attribute {node.attr!r}"
        elif isinstance(node, ast.Name) and node.id.startswith("_"):
            bad = f"the name {node.id!r}"
        elif builtins_open and isinstance(node, ast.Name) and hasattr(builtins, node.id) and node.id not in SAFE_BUILTINS:
            bad = f"the built-in {node.id!r}"
        if bad is not None:
            raise FileFormatError(
                origin, f"xacro expression {shown!r} uses {bad}, refused (untrusted descriptions may not run code)"
            )


def _checked(original: Any, origin: Path, *, builtins_open: bool) -> Any:
    def _eval(expr: Any, *args: Any, **kwargs: Any) -> Any:
        if isinstance(expr, str):
            check_expression(expr, origin, builtins_open=builtins_open)
        return original(expr, *args, **kwargs)

    return _eval


def _inside(real: Path, roots: Sequence[Path]) -> bool:
    return any(real.is_relative_to(r) for r in roots)


def _guarded_open(origin: Path, roots: Sequence[Path]) -> Any:
    def _open(file: Any, mode: str = "r", *args: Any, **kwargs: Any) -> Any:
        if not isinstance(file, (str, os.PathLike)) or any(c in mode for c in "wax+"):
            raise FileFormatError(origin, f"xacro tried to open {file!r} in mode {mode!r}; only reading files is allowed")
        real = Path(os.path.realpath(file))
        if not _inside(real, roots):
            where = ", ".join(str(r) for r in roots)
            raise FileFormatError(origin, f"xacro reads {str(file)!r} ({real}), outside the robot's folders ({where})")
        try:
            st = os.stat(real)
        except OSError as exc:
            raise FileFormatError(origin, f"xacro include {str(file)!r}: {exc.strerror}") from None
        if not stat.S_ISREG(st.st_mode):
            raise FileFormatError(origin, f"xacro include {str(file)!r} is not a regular file")
        if st.st_size > MAX_XACRO_BYTES:
            raise FileFormatError(origin, f"xacro include {str(file)!r} is {st.st_size} bytes (limit {MAX_XACRO_BYTES})")
        with builtins.open(real, "rb") as fh:
            data = fh.read(MAX_XACRO_BYTES + 1)
        if "b" in mode:
            return io.BytesIO(data)
        try:
            return io.StringIO(data.decode("utf-8"))
        except UnicodeDecodeError as exc:
            raise FileFormatError(origin, f"xacro include {str(file)!r} is not UTF-8 text: {exc}") from None

    return _open


def _no_env(origin: Path) -> Any:
    def _refuse(name: Any, *args: Any, **kwargs: Any) -> str:
        raise FileFormatError(origin, f"xacro reads the environment variable {name!r}: $(env) / $(optenv) are refused")

    return _refuse


def _without_reflection(symbols: Any) -> Any:
    """A copy of xacro's global symbol table without :data:`REFLECTIVE` (also inside its ``python`` namespace)."""
    out = {k: v for k, v in dict.items(symbols) if k not in REFLECTIVE}  # a plain dict in xacro 2.x
    for key, value in out.items():
        if isinstance(value, dict) and any(n in dict.keys(value) for n in REFLECTIVE):  # the ``python`` namespace
            ns = type(value)()  # xacro's NameSpace: a dict whose lookups fall back to an (empty) parent
            dict.update(ns, {k: v for k, v in dict.items(value) if k not in REFLECTIVE})
            out[key] = ns
    return out


@contextmanager
def confined(origin: Path, roots: Sequence[Path]) -> Iterator[Any]:
    """While active, xacro may read only regular files inside ``roots`` (real paths), never the environment,
    and its expressions cannot reach ``vars`` / ``type``. Yields the ``xacro`` module."""
    try:
        import xacro
        from xacro import substitution_args as subst
    except ImportError as exc:
        raise MissingDependencyError(module="xacro", extra="robotics") from exc
    real_roots = [Path(os.path.realpath(r)) for r in roots]
    refuse = _no_env(origin)
    with _LOCK:
        saved = (xacro.__dict__.get("open"), xacro._global_symbols, subst._eval_env, subst._eval_optenv)
        saved_dict = {k: subst._eval_dict.get(k) for k in ("env", "optenv")}
        saved_eval = (xacro.safe_eval, subst._eval)
        try:
            xacro.open = _guarded_open(origin, real_roots)  # shadows the builtin inside the xacro module only
            xacro._global_symbols = _without_reflection(saved[1])
            xacro.safe_eval = _checked(saved_eval[0], origin, builtins_open=False)
            subst._eval = _checked(saved_eval[1], origin, builtins_open=True)
            subst._eval_env = subst._eval_optenv = refuse
            subst._eval_dict.update(env=refuse, optenv=refuse)
            yield xacro
        finally:
            if saved[0] is None:
                xacro.__dict__.pop("open", None)
            else:
                xacro.open = saved[0]
            xacro._global_symbols, subst._eval_env, subst._eval_optenv = saved[1], saved[2], saved[3]
            xacro.safe_eval, subst._eval = saved_eval
            subst._eval_dict.update(saved_dict)


def expand(path: Path, roots: Sequence[Path]) -> str:
    """URDF text of xacro file ``path``, expanded under :func:`confined` with ``roots`` (``path``'s folder is
    always allowed).

    Raises:
        FileFormatError: the expansion reads outside ``roots``, reads the environment, uses a refused name,
            or xacro fails (its message).
        MissingDependencyError: xacro is not installed.
    """
    path = Path(path)
    with confined(path, [path.resolve().parent, *roots]) as xacro:
        try:
            return xacro.process_file(str(path)).toxml()
        except FileFormatError:
            raise
        except RecursionError:
            raise FileFormatError(path, "xacro expansion nests too deep (a recursive macro or include?)") from None
        except Exception as exc:  # xacro raises XacroException, xml.parsers.expat errors, NameError, ...
            cause: BaseException | None = exc
            for _ in range(16):  # xacro wraps what its expressions raise (XacroException.exc, __context__)
                if cause is None or isinstance(cause, FileFormatError):
                    break
                cause = getattr(cause, "exc", None) or cause.__cause__ or cause.__context__
            if isinstance(cause, FileFormatError):
                raise cause from None
            msg = " ".join(str(exc).split())
            if "is not defined" in msg and any(f"name '{n}'" in msg for n in REFLECTIVE):
                msg = f"{msg} (refused: {', '.join(REFLECTIVE)} give xacro expressions access to any Python object)"
            raise FileFormatError(path, f"xacro expansion failed: {msg}") from exc
