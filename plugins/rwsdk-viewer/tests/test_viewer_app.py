"""Viewer and open_viewer on a real viser server: tracks follow the slider, invalid frames are hidden."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from viewer_testlib import demo, free_port, kind_demo, trajectory, write_files, write_kind_files

import rwsdk
from rwsdk.conventions import matrix_to_quat_wxyz
from rwsdk.errors import FileFormatError, ValidationError

pytest.importorskip("viser")
pytest.importorskip("pinocchio")


def _demo_with_gap(gap: int, thumb_lost: int) -> rwsdk.HOIDemo:
    """The hand lost at frame ``gap``, and only its thumb tip (keypoint 4) lost at frame ``thumb_lost``."""
    d = rwsdk.canonicalize(demo())[0]
    h = d.hands[0]
    valid = np.array(h.valid, bool).copy()
    valid[gap] = False
    kp = h.keypoints.copy()
    kp[gap] = np.nan
    kp[thumb_lost, 4] = np.nan
    kv = np.ones(kp.shape[:2], bool)
    kv[thumb_lost, 4] = False
    new = dataclasses.replace(h, valid=valid, keypoints=kp, confidence=None, keypoint_valid=kv)
    return dataclasses.replace(d, hands=(new,))


def test_slider_poses_demo_and_robot() -> None:
    from rwsdk_viewer.app import Viewer, error_color

    d = _demo_with_gap(gap=7, thumb_lost=12)
    traj = trajectory("so100")
    viewer = Viewer(d, [traj], [rwsdk.get_embodiment("so100").posed_model(traj)], port=free_port())
    try:
        (h, pts, lines) = viewer.demo_layer._hands[0]
        (o, obj) = viewer.demo_layer._objects[0]
        viewer.slider.value = 30  # what a browser's slider drag does on the server
        np.testing.assert_allclose(pts.points, h.keypoints[30], atol=1e-6)
        np.testing.assert_allclose(obj.position, o.poses[30][:3, 3], atol=1e-6)
        np.testing.assert_allclose(np.abs(np.dot(obj.wxyz, matrix_to_quat_wxyz(o.poses[30][:3, :3]))), 1.0, atol=1e-6)
        assert pts.visible and lines.visible
        r = viewer._robots[0]
        expected = r.visual.poses(r.frames[30])
        np.testing.assert_allclose([hd.position for hd in r.handles], expected[:, :3, 3], atol=1e-6)
        # time from the start of the capture, not its raw clock
        assert float(viewer.time_text.value) == pytest.approx(d.timestamps[30] - d.timestamps[0], abs=1e-3)
        # the TCP marker sits on the trajectory's TCP, coloured by that frame's error
        k = int(r.frames[30])
        np.testing.assert_allclose(r.tcp.position, traj.ee_poses[k][:3, 3], atol=1e-6)
        assert tuple(r.tcp_dot.color) == error_color(float(traj.pos_residual[k]), bool(traj.converged[k]))
        viewer.show(7)
        assert not pts.visible and not lines.visible  # the tracker lost the hand: nothing is drawn
        np.testing.assert_allclose(pts.points, h.keypoints[30], atol=1e-6)  # and its NaN never reach the scene
        viewer.show(8)
        assert pts.visible
        viewer.show(12)  # one keypoint missing: it and its bone (3, 4) are left out, the rest drawn
        assert pts.visible and pts.points.shape == (20, 3) and lines.points.shape == (22, 2, 3)
        np.testing.assert_allclose(pts.points, np.delete(h.keypoints[12], 4, axis=0), atol=1e-6)
    finally:
        viewer.stop()


def test_open_viewer_from_files(tmp_path) -> None:
    from rwsdk_viewer.loading import open_viewer

    demo_path, traj_paths = write_files(tmp_path, ("so100",))
    viewer = open_viewer(demo_path, traj_paths, port=free_port())
    try:
        assert viewer.demo_layer.demo.frame == "canonical"  # the world-frame file was canonicalized, like the trajectory
        assert len(viewer._robots) == 1 and len(viewer.clock) == demo().num_frames
    finally:
        viewer.stop()
    alone = open_viewer(traj_paths[0], port=0)  # a trajectory file alone: robot only; port 0: the OS picks one
    try:
        assert alone.demo_layer is None and len(alone._robots) == 1 and alone.port > 0
    finally:
        alone.stop()


def test_bad_inputs(tmp_path) -> None:
    from rwsdk_viewer.app import Viewer
    from rwsdk_viewer.loading import open_viewer

    with pytest.raises(FileFormatError, match="no such file"):
        open_viewer(tmp_path / "missing.npz")
    with pytest.raises(ValidationError, match="nothing to show"):
        Viewer(None, [], [], port=free_port())
    with pytest.raises(ValidationError, match="one per trajectory"):
        Viewer(None, [trajectory("so100")], [], port=free_port())


def _robot_parts(viewer, k: int, frame: int):
    """(P, 3) drawn positions of robot ``k``'s parts after ``viewer.show(frame)``, and the expected ones."""
    viewer.show(frame)
    r = viewer._robots[k]
    return np.array([h.position for h in r.handles]), r.visual.poses(int(r.frames[frame]))[:, :3, 3]


def test_a_bvh_alone_opens_framed_on_the_body(tmp_path) -> None:
    """A body demo without hands or objects opens (the camera framed on the body); the skeleton follows the slider."""
    from rwsdk_viewer.loading import open_viewer

    path = rwsdk.save(kind_demo("body"), tmp_path / "body.npz")
    viewer = open_viewer(path, port=free_port())
    try:
        body = viewer.demo_layer.demo.body
        assert viewer.demo_layer._body is not None and not viewer._robots
        centre = np.nanmedian(body.positions.reshape(-1, 3), axis=0)
        assert np.linalg.norm(viewer.camera_target - centre) < 0.3  # looking at the body, not at the origin
        assert np.linalg.norm(viewer.camera_position - viewer.camera_target) >= 1.0
        viewer.show(10)
        np.testing.assert_allclose(viewer.demo_layer._body[0].points, body.positions[10], atol=1e-5)
    finally:
        viewer.stop()


@pytest.mark.parametrize(("source", "embodiment"), [("body", "g1"), ("hand", "allegro-right"), ("hand", "ur5e-inspire-right")])
def test_open_viewer_draws_every_kind(tmp_path, source: str, embodiment: str) -> None:
    """A humanoid on its BVH (robot from its model file plus the skeleton), a hand and an arm + hand composite on
    their MediaPipe recording: each robot's parts follow the slider where its posed model puts them."""
    from rwsdk_viewer.loading import open_viewer

    demo_path, traj_path = write_kind_files(tmp_path, source, embodiment)
    viewer = open_viewer(demo_path, [traj_path], port=free_port())
    try:
        assert len(viewer._robots) == 1 and len(viewer._robots[0].handles) >= 5
        assert (viewer.demo_layer._body is not None) == (source == "body")
        last = len(viewer.clock) - 1
        drawn0, expected0 = _robot_parts(viewer, 0, 0)
        np.testing.assert_allclose(drawn0, expected0, atol=1e-5)
        drawn1, expected1 = _robot_parts(viewer, 0, last)
        np.testing.assert_allclose(drawn1, expected1, atol=1e-5)
        assert np.abs(drawn1 - drawn0).max() > 1e-3  # re-posed between the first and the last frame
    finally:
        viewer.stop()


def test_a_trajectorys_own_objects_are_drawn_where_it_puts_them() -> None:
    """An arm carries the demo's box (drawn once, by the demo layer); a trajectory whose box moved off the demo's
    (a humanoid's box retargeted with its shorter body) draws its own at its poses, hidden where invalid; a saved
    trajectory viewed alone draws its objects with the demo's mesh name-matched or its own."""
    from rwsdk_viewer.app import SAME_OBJECT_M, Viewer, own_objects

    d = rwsdk.canonicalize(demo())[0]
    traj = trajectory("so100")
    assert traj.objects and own_objects(traj, d, np.arange(d.num_frames)) == []  # the demo's box, not drawn twice
    box = traj.objects[0]
    poses = box.poses.copy()
    poses[:, 2, 3] += 10 * SAME_OBJECT_M
    valid = np.ones(traj.num_frames, bool)
    valid[5] = False
    moved = dataclasses.replace(traj, objects=(dataclasses.replace(box, poses=poses, valid=valid, mesh=None),))
    posed = rwsdk.get_embodiment("so100").posed_model(moved)
    for shown in (d, None):
        viewer = Viewer(shown, [moved], [posed], port=free_port())
        try:
            r = viewer._robots[0]
            assert [o.name for o, _ in r.objects] == [box.name]
            (o, handle) = r.objects[0]
            viewer.show(20)
            k = int(r.frames[20])
            np.testing.assert_allclose(handle.position, poses[k][:3, 3], atol=1e-6)
            np.testing.assert_allclose(np.abs(np.dot(handle.wxyz, matrix_to_quat_wxyz(poses[k][:3, :3]))), 1.0, atol=1e-6)
            frame5 = int(np.flatnonzero(r.frames == 5)[0])
            viewer.show(frame5)
            assert not handle.visible
            viewer.show(20)
            assert handle.visible
        finally:
            viewer.stop()


def test_error_plot_leaves_frames_without_a_solve_as_gaps() -> None:
    """A frame without a solve (NaN error) is no point of the plot (it was plotted as 0 mm, a perfect frame), and
    no series' line spans it: every series is one run of solved frames (viser sends NaN, never null, to uPlot)."""
    from rwsdk_viewer.app import Viewer

    d = rwsdk.canonicalize(demo())[0]
    traj = trajectory("so100")
    res = np.asarray(traj.pos_residual, float).copy()
    unsolved = np.zeros(len(res), bool)
    unsolved[[0, 10, 11, 12, 25]] = True
    res[unsolved] = np.nan
    conv = np.asarray(traj.converged, bool) & ~unsolved
    traj = dataclasses.replace(traj, pos_residual=res, converged=conv)
    viewer = Viewer(d, [traj], [rwsdk.get_embodiment("so100").posed_model(traj)], port=free_port())
    try:
        r = viewer._robots[0]
        expected = res[r.frames] * 1e3  # (N,) [mm] at each clock frame
        runs = np.array(viewer._plot_data[1:-1])  # the robot's series (time first, "now" last)
        assert len(viewer.plot.series) == len(viewer._plot_data)
        assert {s["label"] for s in viewer.plot.series[1:-1]} == {"so100 [mm]"}
        gaps = ~np.isfinite(expected)
        assert gaps.any() and not np.isfinite(runs[:, gaps]).any()  # no series has a value at an unsolved frame
        for run in runs:  # each series is one contiguous run of finite values
            idx = np.flatnonzero(np.isfinite(run))
            assert len(idx) and np.all(np.diff(idx) == 1)
            np.testing.assert_allclose(run[idx], expected[idx], atol=1e-9)
        np.testing.assert_allclose(np.nansum(np.nan_to_num(runs), axis=0)[~gaps], expected[~gaps], atol=1e-9)
        assert len(runs) == len(np.flatnonzero(np.diff(np.concatenate([[0], (~gaps).astype(int), [0]])))) // 2
        # uPlot seeds a series' y range with its first non-null value: a NaN there made the y scale NaN in
        # Chromium (nothing drawn), so only finite series may enter the range
        for spec, arr in zip(viewer.plot.series[1:], viewer._plot_data[1:]):
            assert spec.get("auto", True) is False or np.isfinite(arr).all(), spec["label"]
        # what the browser gets: the same arrays, NaN at the gaps (viser casts to float64)
        sent = viewer.plot.data
        assert all(np.isnan(a[gaps]).all() for a in sent[1:-1])
        viewer.show(int(np.flatnonzero(gaps)[0]))
        assert r.text.value.startswith("no solve")
    finally:
        viewer.stop()


def test_composite_tcp_marker_is_the_fk_of_its_tcp_definition() -> None:
    """ur5e-inspire-right: the marker is the composite's TCP, the arm's ``flange @ arm.spec.tcp`` that its
    ``ee_poses`` and ``targets`` refer to, by rwsdk's own FK of the arm columns (not the flange, not the palm);
    a file whose ``ee_poses`` are not its joints' FK still gets the marker on the drawn robot."""
    from rwsdk_viewer.app import Viewer
    from rwsdk_viewer.loading import robot_visual
    from viewer_testlib import kind_trajectory

    emb = rwsdk.get_embodiment("ur5e-inspire-right")
    good = kind_trajectory("ur5e-inspire-right")
    arm = emb.arm.model
    q = np.asarray(good.q, float)[:, : arm.nq]
    fk = np.stack([arm.fk(qk) for qk in q])
    world = good.ee_poses[0] @ np.linalg.inv(fk[0])  # the posed base (posed_composite): ee_poses[0] = its FK
    expected = world @ fk  # (T, 4, 4) the TCP by rwsdk's FK
    shifted = np.asarray(good.ee_poses, float).copy()
    shifted[1:, :3, 3] += [0.03, -0.02, 0.01]  # stored poses that are not the joints' FK (frame 0 keeps the base)
    bad = dataclasses.replace(good, ee_poses=shifted)
    for traj in (good, bad):
        visual = robot_visual(emb, traj)
        viewer = Viewer(None, [traj], [visual.posed], port=free_port(), visuals=[visual])
        try:
            r = viewer._robots[0]
            for i in (0, len(viewer.clock) // 2, len(viewer.clock) - 1):
                viewer.show(i)
                k = int(r.frames[i])
                np.testing.assert_allclose(r.tcp.position, expected[k][:3, 3], atol=1e-6)
                np.testing.assert_allclose(r.tcp_dot.position, expected[k][:3, 3], atol=1e-6)
                flange = visual.frame_pose(k, arm.ee_frame)
                np.testing.assert_allclose(flange @ emb.arm.spec.tcp, expected[k], atol=1e-6)  # the drawn arm's TCP
                assert np.linalg.norm(r.tcp.position - flange[:3, 3]) == pytest.approx(
                    np.linalg.norm(emb.arm.spec.tcp[:3, 3]), abs=1e-6
                )
                if traj is good:  # rwsdk's own trajectory: its ee_poses and targets are that point
                    np.testing.assert_allclose(r.tcp.position, traj.ee_poses[k][:3, 3], atol=1e-6)
                    assert np.linalg.norm(traj.targets[k][:3, 3] - expected[k][:3, 3]) == pytest.approx(
                        float(traj.pos_residual[k]), abs=1e-6
                    )
        finally:
            viewer.stop()
