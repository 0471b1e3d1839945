"""Finding the reader for a path and loading a demo through it."""

from __future__ import annotations

import zipfile
import zlib
from pathlib import Path
from typing import Any

from rwsdk.core.demo import HOIDemo
from rwsdk.errors import FileFormatError, PluginLoadError, ReaderNotFoundError, RwsdkError
from rwsdk.io.input_files import check_input_path
from rwsdk.plugins.registry import Registry, default_registry


def find_reader(path: str | Path, registry: Registry | None = None) -> str:
    """Name of the one installed reader whose ``sniff`` recognises ``path``.

    Raises:
        FileFormatError: ``path`` does not exist.
        ReaderNotFoundError: no reader (or several) recognise it; pass a reader name.
    """
    path = Path(path)
    check_input_path(path)  # a FIFO or device is never sniffed: open() on a FIFO blocks
    reg = registry or default_registry()
    names = reg.names("reader")
    hits = []
    for name in names:
        try:
            reader = reg.get("reader", name)
        except PluginLoadError:
            continue
        try:
            if reader.sniff(path):
                hits.append(name)
        except Exception:  # sniff must not raise for foreign input; a broken one is ignored here
            continue
    if len(hits) == 1:
        return hits[0]
    if len(hits) > 1:
        raise ReaderNotFoundError(path, names).with_detail(f"several readers recognise it ({', '.join(hits)})")
    raise ReaderNotFoundError(path, names)


def load_demo(path: str | Path, reader: str | None = None, registry: Registry | None = None, **options: Any) -> HOIDemo:
    """Read ``path`` into an :class:`HOIDemo` with the named reader, or the one that recognises it.

    Readers record in ``demo.provenance`` what they read and what they converted.

    Raises:
        FileFormatError: ``path`` is missing, not a folder or regular file (a FIFO, a device), or the reader fails on
            it (what a reader raises untyped on hostile input, memory, recursion or overflow included, is named).
    """
    path = Path(path)
    check_input_path(path)
    reg = registry or default_registry()
    name = reader or find_reader(path, reg)
    plugin = reg.get("reader", name)
    if not path.exists():
        raise FileFormatError(path, "no such file or directory")
    try:
        demo = plugin.read(path, **options)
    except RwsdkError:
        raise
    except (OSError, ValueError, KeyError, IndexError, TypeError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
        raise FileFormatError(path, f"reader {name!r} failed: {type(exc).__name__}: {exc}") from exc
    except (MemoryError, RecursionError, OverflowError) as exc:
        what = (
            "needs more memory than there is"
            if isinstance(exc, MemoryError)
            else "nests too deep"
            if isinstance(exc, RecursionError)
            else "overflows"
        )
        raise FileFormatError(path, f"reader {name!r} failed: the input {what} ({type(exc).__name__}: {exc})") from None
    prov = dict(demo.provenance)
    prov.setdefault("reader", name)
    prov.setdefault("source", str(path))
    return demo.replace(provenance=prov)
