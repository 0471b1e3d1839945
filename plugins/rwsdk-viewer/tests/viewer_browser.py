"""Screenshots of a page in a real headless Chromium, driven over the DevTools protocol, and the pixel geometry
the screenshot tests check with (world points projected by the browser's camera, changed-pixel masks).

``chromium --screenshot --virtual-time-budget`` hangs now and then on a page that keeps a
websocket open (viser's), so :class:`Browser` starts Chromium with ``--remote-debugging-port=0``, navigates once,
and captures screenshots of the live page whenever asked.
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
        self._log = open(profile / "chromium.log", "wb")
        self.proc = subprocess.Popen([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", "--remote-debugging-port=0",
                                      "about:blank"], stdout=self._log, stderr=subprocess.STDOUT)  # fmt: skip
        try:
            self.ws = connect(_devtools_page(profile, self.proc, deadline), max_size=None, open_timeout=20).__enter__()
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


def project(points: np.ndarray, camera: object, size: tuple[int, int] = (1024, 768)) -> np.ndarray:
    """(N, 2) pixel (column, row) of world points (N, 3) [m] seen by a viser client ``camera`` (its position,
    look_at, up_direction and vertical fov, as the browser reports them) on a ``size`` (width, height) canvas;
    NaN behind the camera."""
    w, h = size
    pos, target = np.asarray(camera.position, float), np.asarray(camera.look_at, float)
    up = np.asarray(camera.up_direction, float)
    fwd = (target - pos) / np.linalg.norm(target - pos)
    right = np.cross(fwd, up)
    right /= np.linalg.norm(right)
    cam_up = np.cross(right, fwd)
    d = np.asarray(points, float) - pos
    depth = d @ fwd
    t = np.tan(float(camera.fov) / 2.0)
    x = (d @ right) / (depth * t * w / h)
    y = (d @ cam_up) / (depth * t)
    px = np.stack([(x + 1.0) / 2.0 * w, (1.0 - y) / 2.0 * h], axis=1)
    px[depth <= 0] = np.nan
    return px


# the parts of the page the GUI covers: the control panel (right) and the software-WebGL notice (top left)
COVERED = ((680, 1024, 0, 768), (0, 320, 0, 160))


def in_view(px: np.ndarray, margin: int = 8, size: tuple[int, int] = (1024, 768)) -> np.ndarray:
    """(N,) bool: pixel inside the canvas and not under the GUI."""
    ok = np.isfinite(px).all(axis=1) & (px[:, 0] >= margin) & (px[:, 0] < size[0] - margin)
    ok &= (px[:, 1] >= margin) & (px[:, 1] < size[1] - margin)
    for x0, x1, y0, y1 in COVERED:
        ok &= ~((px[:, 0] >= x0 - margin) & (px[:, 0] < x1 + margin) & (px[:, 1] >= y0 - margin) & (px[:, 1] < y1 + margin))
    return ok


def changed(a: np.ndarray, b: np.ndarray, threshold: int = 40) -> np.ndarray:
    """(H, W) bool: pixels that differ between two screenshots (any channel by more than ``threshold``), outside the GUI."""
    m = np.abs(a.astype(int) - b.astype(int)).max(axis=2) > threshold
    for x0, x1, y0, y1 in COVERED:
        m[y0:y1, x0:x1] = False
    return m


def hits(mask: np.ndarray, px: np.ndarray, radius: int = 4) -> np.ndarray:
    """(N,) bool: a pixel of ``mask`` lies within ``radius`` px of each (in-view) projected point."""
    out = np.zeros(len(px), bool)
    h, w = mask.shape
    for i, (u, v) in enumerate(px):
        if not np.isfinite(u + v):
            continue
        c, r = int(np.rint(u)), int(np.rint(v))
        out[i] = mask[max(r - radius, 0) : min(r + radius + 1, h), max(c - radius, 0) : min(c + radius + 1, w)].any()
    return out
