"""Screenshots of a page in a real headless Chromium, driven over the DevTools protocol.

``chromium --screenshot --virtual-time-budget`` hangs now and then on a page that keeps a
websocket open (viser's), so the test starts Chromium with ``--remote-debugging-port=0``, navigates,
and captures screenshots until ``ready(image)`` holds or the deadline passes (then the last one).
"""

from __future__ import annotations

import base64
import json
import shutil
import subprocess
import time
import urllib.request
from collections.abc import Callable
from pathlib import Path

import numpy as np

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--use-angle=swiftshader", "--enable-unsafe-swiftshader",  # software WebGL: no GPU needed
    "--window-size=1024,768",
)  # fmt: skip


def _devtools_page(profile: Path, proc: subprocess.Popen, deadline: float) -> str:
    """The websocket URL of Chromium's first page target."""
    port_file = profile / "DevToolsActivePort"
    while not port_file.is_file() or not port_file.read_text().strip():
        if proc.poll() is not None or time.monotonic() > deadline:
            raise RuntimeError(f"chromium did not start (rc {proc.poll()}); see {profile / 'chromium.log'}")
        time.sleep(0.1)
    port = int(port_file.read_text().split()[0])
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as r:
        pages = [t for t in json.load(r) if t.get("type") == "page"]
    if not pages:
        raise RuntimeError("chromium has no page target")
    return str(pages[0]["webSocketDebuggerUrl"])


class Browser:
    """One headless Chromium showing one page: :meth:`open` navigates, :meth:`capture` screenshots it as it is now
    (the page follows the server over its websocket, so a change on the server shows without a reload)."""

    def __init__(self, profile: Path, timeout_s: float = 60.0) -> None:
        from websockets.sync.client import connect

        if CHROMIUM is None:
            raise RuntimeError("chromium is not installed")
        profile.mkdir(parents=True, exist_ok=True)
        (profile / "DevToolsActivePort").unlink(missing_ok=True)  # a previous run's port
        self.timeout_s = timeout_s
        deadline = time.monotonic() + timeout_s
        self._log = open(profile / "chromium.log", "wb")  # noqa: SIM115 (closed in close())
        self.proc = subprocess.Popen([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", "--remote-debugging-port=0",
                                      "about:blank"], stdout=self._log, stderr=subprocess.STDOUT)  # fmt: skip
        try:
            self.ws = connect(_devtools_page(profile, self.proc, deadline), max_size=None, open_timeout=20)
        except BaseException:
            self.close()
            raise
        self._ids = iter(range(1, 1_000_000))
        self.call("Emulation.setDeviceMetricsOverride", width=1024, height=768, deviceScaleFactor=1, mobile=False)

    def call(self, method: str, **params: object) -> dict:
        mid = next(self._ids)
        self.ws.send(json.dumps({"id": mid, "method": method, "params": params}))
        deadline = time.monotonic() + self.timeout_s
        while True:
            msg = json.loads(self.ws.recv(timeout=max(deadline - time.monotonic(), 1.0)))
            if msg.get("id") == mid:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})

    def open(self, url: str) -> None:
        self.call("Page.navigate", url=url)

    def capture(self, out: Path | None = None) -> np.ndarray:
        """(768, 1024, 3) uint8 RGB screenshot of the page now (also written to ``out``)."""
        import imageio.v3 as iio

        png = base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])
        if out is not None:
            out.write_bytes(png)
        return np.asarray(iio.imread(png, extension=".png"))[..., :3]

    def until(self, ready: Callable[[np.ndarray], bool], out: Path | None = None, timeout_s: float = 60.0) -> np.ndarray:
        """Screenshots every 0.5 s until ``ready(image)`` holds (or ``timeout_s``: the last one)."""
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                img = self.capture(out)
            except RuntimeError as exc:  # the page target is swapped while it navigates: not attached for a moment
                if "Not attached" not in str(exc) or time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
                continue
            if ready(img) or time.monotonic() > deadline:
                return img
            time.sleep(0.5)

    def close(self) -> None:
        ws = getattr(self, "ws", None)
        if ws is not None:
            ws.close()
        self.proc.terminate()
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(timeout=10)
        self._log.close()


def screenshot(url: str, out: Path, profile: Path, ready: Callable[[np.ndarray], bool], timeout_s: float = 120.0) -> np.ndarray:
    """(768, 1024, 3) uint8 RGB screenshot of ``url`` once ``ready`` holds (or at ``timeout_s``); also written to ``out``."""
    import imageio.v3 as iio
    from websockets.sync.client import connect

    if CHROMIUM is None:
        raise RuntimeError("chromium is not installed")
    profile.mkdir(parents=True, exist_ok=True)
    deadline = time.monotonic() + timeout_s
    with open(profile / "chromium.log", "wb") as log:
        proc = subprocess.Popen([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", "--remote-debugging-port=0", "about:blank"],
                                stdout=log, stderr=subprocess.STDOUT)  # fmt: skip
    try:
        with connect(_devtools_page(profile, proc, deadline), max_size=None, open_timeout=20) as ws:
            ids = iter(range(1, 1_000_000))

            def call(method: str, **params: object) -> dict:
                mid = next(ids)
                ws.send(json.dumps({"id": mid, "method": method, "params": params}))
                while True:
                    msg = json.loads(ws.recv(timeout=max(deadline - time.monotonic(), 1.0)))
                    if msg.get("id") == mid:
                        if "error" in msg:
                            raise RuntimeError(f"{method}: {msg['error']}")
                        return msg.get("result", {})

            call("Emulation.setDeviceMetricsOverride", width=1024, height=768, deviceScaleFactor=1, mobile=False)
            call("Page.navigate", url=url)
            while True:
                time.sleep(1.0)
                png = base64.b64decode(call("Page.captureScreenshot", format="png")["data"])
                img = np.asarray(iio.imread(png, extension=".png"))[..., :3]
                if ready(img) or time.monotonic() > deadline:
                    out.write_bytes(png)
                    return img
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)
