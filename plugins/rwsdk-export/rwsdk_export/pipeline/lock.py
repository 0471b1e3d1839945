"""One ``rwsdk run`` per output folder: ``out/run.lock``, an advisory ``flock`` holding the holder's pid.

The kernel releases a ``flock`` when its holder dies (kill -9 included), so a lock is never left held by a dead
run; a file still naming a pid that no longer runs is a stale record of a killed run, reported and taken over. A
second run on the same folder waits up to ``wait`` seconds for the first, then raises :class:`RunInProgressError`
naming the holder. The pool's forked workers share the lock (same open file), so orphaned workers of a killed
driver keep the folder locked until they finish. Needs ``fcntl`` (POSIX).
"""

from __future__ import annotations

import json
import os
import socket
import time
import warnings
from pathlib import Path
from typing import Any

from rwsdk.errors import RwsdkError

LOCK_NAME = "run.lock"


class RunInProgressError(RwsdkError):
    """Another live run holds the output folder's lock."""

    def __init__(self, out: Path, holder: dict[str, Any], waited: float):
        self.out, self.holder, self.waited = out, holder, waited
        who = f"pid {holder.get('pid', '?')} on {holder.get('host', '?')} since {holder.get('started', '?')}"
        super().__init__(
            f"{out}: another rwsdk run ({who}) is writing this output folder; waited {waited:g} s "
            "(rwsdk run --wait SECONDS waits longer)"
        )


def _read(path: Path) -> dict[str, Any]:
    try:
        doc = json.loads(path.read_text() or "{}")
    except (OSError, ValueError):
        return {}
    return doc if isinstance(doc, dict) else {}


class RunLock:
    """``with RunLock(out, wait=0.0) as lock:`` holds ``out/run.lock``; ``lock.stale`` is the dead holder's record
    (pid, host, started) when one was taken over, else None."""

    def __init__(self, out: Path, wait: float = 0.0):
        self.path = Path(out) / LOCK_NAME
        self.wait = float(wait)
        self.stale: dict[str, Any] | None = None
        self._fd: int | None = None

    def __enter__(self) -> RunLock:
        import fcntl

        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        start = time.monotonic()
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                waited = time.monotonic() - start
                if waited >= self.wait:
                    os.close(fd)
                    raise RunInProgressError(self.path.parent, _read(self.path), round(waited, 1)) from None
                time.sleep(min(0.2, self.wait - waited))
        old = _read(self.path)
        host = socket.gethostname()
        if old.get("pid") is not None:  # a holder is named but holds no lock: it died without releasing the file
            self.stale = old
            warnings.warn(f"{self.path}: stale lock of a killed run ({old}) taken over", UserWarning, stacklevel=2)
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps({"pid": os.getpid(), "host": host, "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}).encode(), 0)
        os.fsync(fd)
        self._fd = fd
        return self

    def __exit__(self, *exc: object) -> None:
        import fcntl

        if self._fd is None:
            return
        os.ftruncate(self._fd, 0)  # a clean exit leaves no holder; the file stays (unlinking it races a waiter)
        fcntl.flock(self._fd, fcntl.LOCK_UN)
        os.close(self._fd)
        self._fd = None
