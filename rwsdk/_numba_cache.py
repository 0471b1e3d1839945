"""Where numba caches rwsdk's compiled kernels: a folder keyed by the kernels' source, so no stale kernel runs.

numba's on-disk cache (``@njit(cache=True)``) is keyed per source file by that file's timestamp and size, but a
kernel compiles the jitted functions it calls from other files into its own machine code. Change
:func:`rwsdk.ik.lm_core.box_step` and the humanoid kernels in ``rwsdk/embodiments/humanoid/kernels.py`` keep running
the old step from their cache (an editable install, a checkout of another commit): the pinned g1 trajectory was
once written by such a stale kernel and failed on every fresh clone. So, unless the user chose a folder with
``NUMBA_CACHE_DIR``, :func:`configure` (run by ``import rwsdk``) points numba at
``$XDG_CACHE_HOME/rwsdk/numba/<key>`` (default ``~/.cache``), the key hashing the numba version and the text of every
rwsdk module that caches a kernel: any change to any kernel source compiles all of them afresh once.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
MARKER = b"cache=True"


def kernel_sources() -> list[Path]:
    """Every module of the rwsdk package that caches a numba kernel (its text holds ``cache=True``), sorted."""
    return sorted(p for p in PACKAGE.rglob("*.py") if p.name != "_numba_cache.py" and MARKER in p.read_bytes())


def cache_key() -> str:
    """16 hex digits over the numba version and the kernel modules' relative paths and text."""
    try:
        from importlib.metadata import version

        numba_version = version("numba")
    except Exception:  # numba not installed: nothing will be compiled, any key does
        numba_version = "none"
    h = hashlib.sha256(numba_version.encode())
    for p in kernel_sources():
        h.update(str(p.relative_to(PACKAGE)).encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def configure() -> str | None:
    """Point numba's cache at the keyed folder unless ``NUMBA_CACHE_DIR`` is set; the folder used, or None when the
    user's own setting stands."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    folder = str(base / "rwsdk" / "numba" / cache_key())
    os.environ["NUMBA_CACHE_DIR"] = folder  # read by numba when it is imported ...
    numba = sys.modules.get("numba")
    if numba is not None:  # ... or, if it already was, its config attribute (read when a kernel first compiles)
        numba.config.CACHE_DIR = folder
    return folder
