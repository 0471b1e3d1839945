"""The viewer: a viser server with the demo, the retargeted robots and a time slider.

Time is the demo's clock (or the first trajectory's, without a demo); every robot shows the
trajectory sample nearest in time, so trajectories at another rate stay in step with the demo.
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np

from rwsdk.conventions import matrix_to_quat_wxyz
from rwsdk.errors import ValidationError

ROBOT_TINTS: tuple[tuple[int, int, int] | None, ...] = (None, (120, 170, 255), (255, 170, 90), (200, 120, 255))


def nearest_frames(clock: np.ndarray, timestamps: np.ndarray) -> np.ndarray:
    """(N,) index into ``timestamps`` (M,) [s] nearest each time of ``clock`` (N,) [s] (clipped at the ends)."""
    idx = np.clip(np.searchsorted(timestamps, clock), 1, max(len(timestamps) - 1, 1))
    prev = np.clip(idx - 1, 0, len(timestamps) - 1)
    idx = np.clip(idx, 0, len(timestamps) - 1)
    return np.where(np.abs(clock - timestamps[prev]) <= np.abs(timestamps[idx] - clock), prev, idx)


class Viewer:
    """Serves ``demo`` (HOIDemo or None) and ``trajectories`` (RobotTrajectory), each drawn from its ``posed`` model.

    Args:
        posed: one :class:`rwsdk.kinematics.posed.PosedModel` per trajectory (``embodiment.posed_model(trajectory)``:
            arms, hands, humanoids and composites alike), over the trajectory's frames.
        host, port: where the viser server listens (port 0: a free port the OS picks; see :attr:`port`).
    """

    def __init__(self, demo: Any, trajectories: list[Any], posed: list[Any], host: str = "127.0.0.1", port: int = 8080):
        import viser

        from rwsdk_viewer.demo_layer import DemoLayer
        from rwsdk_viewer.robot_visual import RobotVisual

        if demo is None and not trajectories:
            raise ValidationError("view", "a demo or at least one trajectory", "nothing to show")
        if len(posed) != len(trajectories):
            raise ValidationError("Viewer.posed", f"{len(trajectories)} posed models (one per trajectory)", str(len(posed)))
        for traj, pm in zip(trajectories, posed):
            if pm.num_frames != traj.num_frames:
                raise ValidationError(
                    f"Viewer.posed({traj.embodiment})", f"{traj.num_frames} frames like its trajectory", str(pm.num_frames)
                )
        self.clock = np.asarray(demo.timestamps if demo is not None else trajectories[0].timestamps, float)
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.server.scene.set_up_direction("+z")
        self.server.scene.add_grid("/ground", width=2.0, height=2.0, cell_size=0.1, section_size=0.5)
        self.demo_layer = DemoLayer(self.server, demo) if demo is not None else None
        self._robots: list[tuple[Any, np.ndarray, list[Any], Any]] = []
        for k, (traj, pm) in enumerate(zip(trajectories, posed)):
            visual = RobotVisual(pm)
            tint = ROBOT_TINTS[k % len(ROBOT_TINTS)]
            handles = [
                self.server.scene.add_mesh_simple(
                    f"/robots/{k}_{traj.embodiment}/{j}_{p.name}", p.vertices, p.faces, color=tint or p.color
                )
                for j, p in enumerate(visual.parts)
            ]
            frames = nearest_frames(self.clock, np.asarray(traj.timestamps, float))
            self._robots.append((traj, frames, handles, visual))
        self._frame_camera(demo)
        self._lock = threading.Lock()
        gui = self.server.gui
        self.slider = gui.add_slider("frame", min=0, max=max(len(self.clock) - 1, 1), step=1, initial_value=0)
        self.playing = gui.add_checkbox("play", initial_value=False)
        self.time_text = gui.add_text("time [s]", initial_value=f"{self.clock[0]:.3f}", disabled=True)
        self.slider.on_update(lambda _event: self._render(int(self.slider.value)))
        self._render(0)

    def _frame_camera(self, demo: Any) -> None:
        """Initial camera: looking at the demo's valid tracks (hands, objects, body; else the robots' parts at their
        first frame), from a distance that fits them (at least 1.2 m)."""
        pts = [np.zeros((0, 3))]
        if demo is not None:
            pts += [h.keypoints[h.valid].reshape(-1, 3) for h in demo.hands]
            pts += [o.poses[o.valid][:, :3, 3] for o in demo.objects]
            if demo.body is not None:
                b = demo.body
                pts.append((b.positions if b.valid is None else b.positions[b.valid]).reshape(-1, 3))
        allp = np.concatenate(pts)
        allp = allp[np.isfinite(allp).all(axis=1)]
        if not len(allp):
            allp = np.concatenate([visual.poses(0)[:, :3, 3] for _t, _f, _h, visual in self._robots])
        target = np.median(allp, axis=0)
        extent = float(np.percentile(np.linalg.norm(allp - target, axis=1), 95))
        self.camera_target = target
        self.camera_position = target + max(1.0, 2.0 * extent) * np.array([0.85, -0.85, 0.6])
        self.server.initial_camera.look_at = tuple(self.camera_target)
        self.server.initial_camera.position = tuple(self.camera_position)

    @property
    def port(self) -> int:
        return int(self.server.get_port())

    def show(self, i: int) -> None:
        """Move the slider to clock frame ``i`` (clipped) and pose the demo and every robot there."""
        i = int(np.clip(i, 0, len(self.clock) - 1))
        if int(self.slider.value) != i:
            self.slider.value = i  # its on_update callback renders the frame, as a drag in the browser does
        else:
            self._render(i)

    def _render(self, i: int) -> None:
        with self._lock, self.server.atomic():
            if self.demo_layer is not None:
                self.demo_layer.show(i)
            for _traj, frames, handles, visual in self._robots:
                poses = visual.poses(int(frames[i]))
                for h, T in zip(handles, poses):
                    h.position, h.wxyz = T[:3, 3], matrix_to_quat_wxyz(T[:3, :3])
            self.time_text.value = f"{self.clock[i]:.3f}"

    def play_forever(self, stop: threading.Event | None = None) -> None:
        """Serve until ``stop`` is set (or Ctrl-C); advances the slider at the demo's rate while "play" is ticked."""
        stop = stop or threading.Event()
        dt = float(np.median(np.diff(self.clock))) if len(self.clock) > 1 else 0.1
        try:
            while not stop.wait(dt):
                if self.playing.value:
                    self.slider.value = (int(self.slider.value) + 1) % len(self.clock)
        finally:
            self.server.stop()

    def stop(self) -> None:
        self.server.stop()
