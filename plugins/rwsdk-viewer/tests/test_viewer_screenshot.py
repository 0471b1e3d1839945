"""The viewer page in a real headless Chromium (WebGL through SwiftShader), for every embodiment kind on the bundled
real captures: the robot, the human data and the TCP marker are drawn where forward kinematics puts them, and moving
the slider moves them.

Each layer is shown alone (the legend's toggles) and compared with a page where every layer is hidden; the pixels
that changed are that layer. The world points the layer must cover (each link the embodiment's own FK places, the
hand keypoints or body joints of the capture, the trajectory's TCP) are projected with the camera the browser
reports, and each must land on a changed pixel; for the small layers (keypoints, the marker) the changed pixels
must also stay around those points.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from viewer_browser import CHROMIUM, Browser, changed, hits, in_view, project
from viewer_testlib import free_port, write_hot3d_files, write_kind_files

pytest.importorskip("viser")
pytest.importorskip("pinocchio")
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (setup.sh installs it with apt-get)")


def _files(tmp_path: Path, case: str) -> tuple[Path, list[Path]]:
    if case == "arms":  # HOT3D (real Aria capture) on panda (gripper in its URDF) and ur5e (composed Robotiq)
        return write_hot3d_files(tmp_path, ("panda", "ur5e"))
    if case == "hands":  # MediaPipe (real) on a hand and an arm + hand composite
        demo, a = write_kind_files(tmp_path, "hand", "allegro-right")
        _, b = write_kind_files(tmp_path, "hand", "ur5e-inspire-right")
        return demo, [a, b]
    demo, g1 = write_kind_files(tmp_path, "body", "g1")  # CMU BVH (real mocap) on a humanoid
    return demo, [g1]


class Page:
    """A viewer served to one headless Chromium page, with one layer shown at a time."""

    def __init__(self, viewer, browser: Browser, out: Path) -> None:
        self.viewer, self.browser, self.out = viewer, browser, out
        browser.open(f"http://127.0.0.1:{viewer.port}/")
        browser.until(lambda im: im[200:700, :660].std() > 8, timeout_s=150)  # the scene is drawn
        deadline = time.monotonic() + 30
        while not viewer.server.get_clients() and time.monotonic() < deadline:
            time.sleep(0.2)
        self.camera = next(iter(viewer.server.get_clients().values())).camera
        self._steady_camera()
        viewer.grid.visible = False  # its section lines alias differently from one page to the next
        for name in viewer.toggles:
            viewer.set_visible(name, False)
        self.last = self._settle("hidden")
        self.base = self.last

    def _steady_camera(self, timeout_s: float = 30.0) -> None:
        """Wait until the camera the browser reports holds still for 1 s (it eases into the initial view)."""
        deadline = time.monotonic() + timeout_s
        prev, since = None, time.monotonic()
        while time.monotonic() < deadline:
            now = np.concatenate([self.camera.position, self.camera.look_at])
            if prev is None or np.abs(now - prev).max() > 1e-6:
                prev, since = now, time.monotonic()
            elif time.monotonic() - since > 1.0:
                return
            time.sleep(0.1)

    def _settle(self, tag: str) -> np.ndarray:
        """A screenshot once the page shows the server's change (it differs from the last one), then steady."""
        prev = self.last if hasattr(self, "last") else None
        if prev is None:
            time.sleep(1.0)
        # one server message (a toggle; a frame, sent atomically) is drawn in one go: the first changed page is it
        img = self.browser.until(lambda im: prev is None or changed(prev, im).sum() > 30, self.out / f"{tag}.png", 30)
        self.last = img
        return img

    shown: str | None = None

    def _only(self, name: str | None, frame: int | None = None) -> None:
        """Show layer ``name`` alone (None: none), at ``frame``, in one server update (one change of the page)."""
        with self.viewer.server.atomic():
            if self.shown is not None:
                self.viewer.set_visible(self.shown, False)
            if name is not None:
                self.viewer.set_visible(name, True)
            if frame is not None:
                self.viewer.show(frame)
        self.shown = name

    def layer(self, name: str, tag: str) -> np.ndarray:
        """(H, W) bool: the pixels layer ``name`` covers when it alone is shown."""
        self._only(name)
        return changed(self.base, self._settle(tag), threshold=20)

    def frame(self, i: int) -> None:
        """Move the slider to frame ``i``; the page with every layer hidden there is the new reference."""
        self._only(None, i)
        self.base = self._settle(f"hidden_{i}")


def _assert_on(
    mask: np.ndarray, points: np.ndarray, camera, what: str, *, radius: int = 3, near: int | None = None
) -> np.ndarray:
    """Every in-view projected point lands on the layer's pixels (and, with ``near``, the pixels stay within
    ``near`` px of the points' box); the in-view pixel positions."""
    px = project(points[np.isfinite(points).all(axis=1)], camera)
    px = px[in_view(px)]
    assert len(px) >= 1, f"{what}: no point in view"
    hit = hits(mask, px, radius)
    assert hit.mean() >= 0.9, f"{what}: {int((~hit).sum())} of {len(px)} FK points not drawn ({px[~hit][:5].round()})"
    if near is not None:
        ys, xs = np.nonzero(mask)
        lo, hi = px.min(axis=0) - near, px.max(axis=0) + near
        inside = (xs >= lo[0]) & (xs <= hi[0]) & (ys >= lo[1]) & (ys <= hi[1])
        assert inside.mean() > 0.97, f"{what}: drawn away from its points ({inside.mean():.2f} of its pixels near them)"
    return px


def _assert_silhouette(mask: np.ndarray, robot, k: int, camera, what: str, near: int = 4) -> None:
    """The layer's pixels lie on the robot's meshes as its posed model places them at frame ``k`` (every triangle of
    every part at ``RobotVisual.poses``, checked against the embodiment's FK in test_viewer_robot.py), projected."""
    from PIL import Image, ImageDraw
    from scipy.ndimage import binary_dilation

    h, w = mask.shape
    img = Image.new("1", (w, h), 0)
    draw = ImageDraw.Draw(img)
    for T, part in zip(robot.visual.poses(k), robot.visual.parts):
        px = project((T[:3, :3] @ part.vertices.T).T + T[:3, 3], camera)
        for tri in px[part.faces]:
            if np.isfinite(tri).all():
                draw.polygon([tuple(p) for p in tri], fill=1)
    model = binary_dilation(np.asarray(img, bool), iterations=near)
    on = (mask & model).sum() / max(int(mask.sum()), 1)
    assert mask.sum() > 200 and on > 0.95, f"{what}: {1 - on:.2f} of its pixels off its meshes' projection"


def _links(robot, k: int) -> np.ndarray:
    """World positions [m] at trajectory frame ``k`` of the links the embodiment's own FK reports (every posed file)."""
    return np.array([pos[k] for part in robot.visual.posed.parts for pos in part.links.values()])


def _marker_points(robot, k: int) -> np.ndarray:
    """The trajectory's TCP at frame ``k`` and the tips of the marker's axes there (0.04 m), and the target's (0.025 m)."""
    from rwsdk_viewer.app import TARGET_AXES_M, TCP_AXES_M

    poses = [(robot.traj.ee_poses[k], TCP_AXES_M)]
    if robot.traj.targets is not None:
        poses.append((robot.traj.targets[k], TARGET_AXES_M))
    return np.array(
        [T[:3, 3] + length * T[:3, a] for T, length in poses for length, a in ((0.0, 0), *((length, a) for a in range(3)))]
    )


def _human(viewer, i: int) -> tuple[str, np.ndarray]:
    d = viewer.demo
    if d.body is not None:
        return "body", d.body.positions[i]
    h = next(h for h in d.hands if h.side == "right")
    return "right hand", h.keypoints[i]


@needs_chromium
@pytest.mark.parametrize("case", ["arms", "hands", "humanoid"])
def test_page_draws_each_kind_where_fk_puts_it(tmp_path: Path, case: str) -> None:
    from rwsdk_viewer.loading import open_viewer

    demo_path, traj_paths = _files(tmp_path, case)
    viewer = open_viewer(demo_path, traj_paths, port=free_port())
    browser = Browser(tmp_path / "profile", timeout_s=120.0)
    try:
        page = Page(viewer, browser, tmp_path)
        last = len(viewer.clock) - 1
        drawn = {}
        for i in (0, last):
            if i:
                page.frame(i)
            for r in viewer._robots if i == 0 else viewer._robots[:1]:  # every robot at the start, the first at the end
                k = int(r.frames[i])
                mask = page.layer(r.label, f"{r.traj.embodiment}_{i}")
                drawn[r.label, i] = _assert_on(mask, _links(r, k), page.camera, f"{r.label} frame {i}")
                _assert_silhouette(mask, r, k, page.camera, f"{r.label} frame {i}")
                if r.visual.gripper is not None:  # a composed gripper: drawn around the TCP its fingers close on
                    _assert_on(mask, r.traj.ee_poses[k][None, :3, 3], page.camera, f"{r.label} gripper", radius=12)
            name, pts = _human(viewer, i)
            drawn[name, i] = _assert_on(page.layer(name, f"human_{i}"), pts, page.camera, f"{name} frame {i}", near=30)
            r = viewer._robots[-1]
            pts = _marker_points(r, int(r.frames[i]))
            _assert_on(
                page.layer(f"{r.label} markers", f"markers_{i}"), pts, page.camera, f"{r.label} markers", radius=4, near=20
            )
        # "follow": the browser's camera keeps its offset to the hands (or the body) as the slider moves
        viewer.follow.value = True
        viewer.show(0)
        page._steady_camera()
        look0, pos0 = np.array(page.camera.look_at), np.array(page.camera.position)
        viewer.show(last)
        page._steady_camera()  # the browser eases to the moved camera and reports it back
        shift = viewer._focus(last) - viewer._focus(0)
        np.testing.assert_allclose(np.array(page.camera.look_at) - look0, shift, atol=1e-4)
        np.testing.assert_allclose(np.array(page.camera.position) - pos0, shift, atol=1e-4)
        assert np.linalg.norm(shift) > 1e-3
    finally:
        browser.close()
        viewer.stop()
    for (name, i), px in drawn.items():  # the slider moved them: each layer's drawn points moved on the page
        if i == 0 and (name, last) in drawn:
            moved = np.abs(drawn[name, last] - px).max() if drawn[name, last].shape == px.shape else np.inf
            assert moved > 2.0, f"{name}: not moved by the slider ({moved:.1f} px)"
