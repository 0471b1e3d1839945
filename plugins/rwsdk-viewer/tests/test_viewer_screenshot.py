"""The viewer page loads in a real headless Chromium and draws the scene (WebGL through SwiftShader)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from viewer_browser import CHROMIUM, screenshot
from viewer_testlib import free_port, write_files

pytest.importorskip("viser")
pytest.importorskip("pinocchio")


def _count(img: np.ndarray, rule: str) -> int:
    """Pixels of the 3-D canvas (below the GUI panels) that are clearly red / green / robot-blue."""
    r, g, b = (img[160:, :, k].astype(int) for k in range(3))
    masks = {"red": (r > g + 100) & (r > b + 100), "green": (g > r + 50) & (g > b + 40), "blue": (b > r + 70) & (b > g + 30)}
    return int(masks[rule].sum())


def _drawn(img: np.ndarray) -> bool:
    # the right hand (HAND_COLORS["right"]), the object (OBJECT_COLOR), the so100 (ROBOT_TINTS[1])
    return _count(img, "red") > 30 and _count(img, "green") > 100 and _count(img, "blue") > 1000


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (setup.sh installs it with apt-get)")
def test_page_draws_demo_and_robots(tmp_path: Path) -> None:
    from rwsdk_viewer.loading import open_viewer

    demo_path, traj_paths = write_files(tmp_path, ("xarm7", "so100"))
    with pytest.warns(UserWarning, match="left_driver_joint"):  # xarm7's gripper is not in its URDF: not drawn, and said so
        viewer = open_viewer(demo_path, traj_paths, port=free_port())
    try:
        url = f"http://127.0.0.1:{viewer.port}/"
        first = screenshot(url, tmp_path / "frame0.png", tmp_path / "profile0", ready=_drawn)
        viewer.show(len(viewer.clock) - 1)
        last = screenshot(url, tmp_path / "frame_last.png", tmp_path / "profile1", ready=_drawn)
    finally:
        viewer.stop()
    assert first.shape == (768, 1024, 3)
    assert first[160:].std() > 10.0  # not a blank page
    counts = {k: _count(first, k) for k in ("red", "green", "blue")}
    assert _drawn(first), f"scene not drawn: {counts} (screenshot {tmp_path / 'frame0.png'})"
    assert _drawn(last)
    # the scene was re-posed: the robots, hand and object moved between the first and the last frame
    changed = np.abs(first[160:].astype(int) - last[160:].astype(int)).max(axis=2) > 40
    assert changed.sum() > 2000


def _body_pixels(img: np.ndarray) -> int:
    """Pixels of the 3-D canvas in the skeleton's colour (BODY_COLOR, an orange yellow)."""
    r, g, b = (img[160:, :, k].astype(int) for k in range(3))
    return int(((r > b + 90) & (g > b + 50) & (r > g + 15)).sum())


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (setup.sh installs it with apt-get)")
def test_page_draws_a_humanoid_and_its_body(tmp_path: Path) -> None:
    """``rwsdk view 131_01.bvh g1/trajectory.npz``: the G1 (from its model file) and the BVH skeleton are drawn."""
    from rwsdk_viewer.loading import open_viewer
    from viewer_testlib import write_kind_files

    demo_path, traj_path = write_kind_files(tmp_path, "body", "g1")
    viewer = open_viewer(demo_path, [traj_path], port=free_port())
    try:
        url = f"http://127.0.0.1:{viewer.port}/"
        both = screenshot(url, tmp_path / "g1.png", tmp_path / "profile0", ready=lambda im: _body_pixels(im) > 200)
        for h in viewer._robots[0][2]:
            h.visible = False
        alone = screenshot(url, tmp_path / "body.png", tmp_path / "profile1", ready=lambda im: _body_pixels(im) > 200)
    finally:
        viewer.stop()
    assert _body_pixels(both) > 200 and _body_pixels(alone) > 200, "skeleton not drawn"
    robot = np.abs(both[160:].astype(int) - alone[160:].astype(int)).max(axis=2) > 40
    assert robot.sum() > 1500, f"robot not drawn: {robot.sum()} pixels differ (screenshots under {tmp_path})"
