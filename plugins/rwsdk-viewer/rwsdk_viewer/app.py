"""The viewer: a viser server with the demo, the retargeted robots, their TCP / target markers and a time slider.

Time is the demo's clock (or the first trajectory's, without a demo), shown from its start; every robot shows the
trajectory sample nearest in time, so trajectories at another rate stay in step with the demo. Everything (meshes,
poses, markers) is built before the server starts, so a failed start prints no URL.
"""

from __future__ import annotations

import contextlib
import errno
import io
import logging
import socket
import threading
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rwsdk.conventions import matrix_to_quat_wxyz
from rwsdk.errors import PluginNotFoundError, ValidationError

LOG = logging.getLogger("rwsdk_viewer")

# The first robot keeps its model file's colours; later ones are tinted, away from the hands' red and blue, the
# objects' green and the body's orange.
ROBOT_TINTS: tuple[tuple[int, int, int] | None, ...] = (None, (165, 95, 235), (0, 190, 200), (245, 110, 190))
TARGET_COLOR: tuple[int, int, int] = (255, 255, 255)
ROBOT_OBJECT_COLOR: tuple[int, int, int] = (25, 120, 55)  # the first robot's own object: a darker green than the demo's
TCP_AXES_M, TARGET_AXES_M = 0.04, 0.025  # axes lengths of the TCP and target markers
LABEL_LIFT_M = 0.06
ERROR_OK_M = 0.005  # a TCP / fingertip error at or below this is drawn green ...
ERROR_BAD_M = 0.03  # ... at or above this red, yellow in between
FOV_RAD = np.deg2rad(50.0)


def nearest_frames(clock: np.ndarray, timestamps: np.ndarray) -> np.ndarray:
    """(N,) index into ``timestamps`` (M,) [s] nearest each time of ``clock`` (N,) [s] (clipped at the ends)."""
    idx = np.clip(np.searchsorted(timestamps, clock), 1, max(len(timestamps) - 1, 1))
    prev = np.clip(idx - 1, 0, len(timestamps) - 1)
    idx = np.clip(idx, 0, len(timestamps) - 1)
    return np.where(np.abs(clock - timestamps[prev]) <= np.abs(timestamps[idx] - clock), prev, idx)


def error_color(err_m: float, converged: bool = True) -> tuple[int, int, int]:
    """RGB of a per-frame error [m]: green up to ERROR_OK_M, yellow, red from ERROR_BAD_M (and when not converged)."""
    if not converged or not np.isfinite(err_m):
        return (230, 30, 30)
    a = float(np.clip((err_m - ERROR_OK_M) / (ERROR_BAD_M - ERROR_OK_M), 0.0, 1.0))
    return (round(40 + 190 * min(2 * a, 1.0)), round(200 - 170 * max(2 * a - 1, 0.0)), 40)


def error_runs(err: np.ndarray) -> list[np.ndarray]:
    """One (N,) copy of the per-frame errors ``err`` (N,) per run of consecutive finite values, NaN elsewhere (one
    all-NaN array when none is finite): the plot's series of one robot, so that no line spans a frame without a
    solve (see :meth:`Viewer._add_plot`)."""
    err = np.asarray(err, float)
    ok = np.isfinite(err)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(np.int8), [0]])))
    runs = []
    for a, b in zip(edges[::2], edges[1::2]):
        run = np.full(len(err), np.nan)
        run[a:b] = err[a:b]
        runs.append(run)
    return runs or [np.full(len(err), np.nan)]


def check_bindable(host: str, port: int) -> None:
    """Raise ValidationError unless a TCP server can listen on ``host`` (a busy ``port`` is fine: viser takes the
    next free one); viser itself would retry 1000 ports and then wait forever."""
    try:
        infos = socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
    except socket.gaierror as exc:
        raise ValidationError(
            "--host", "an address of this machine (127.0.0.1, 0.0.0.0, a hostname)", f"{host!r}: {exc}"
        ) from None
    family, _, _, _, addr = infos[0]
    with socket.socket(family, socket.SOCK_STREAM) as s:
        try:
            s.bind((addr[0], port, *addr[2:]))
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                return
            raise ValidationError(
                "--host / --port", "an address and port this machine can listen on", f"{host}:{port}: {exc.strerror}"
            ) from None


@contextlib.contextmanager
def quiet_stdout(what: str):
    """Send what viser prints (its URL box, "Server stopped") to the log instead of the terminal."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        yield
    text = buf.getvalue().strip()
    if text:
        LOG.info("viser %s: %s", what, text)


@dataclass
class RobotLayer:
    """One trajectory's robot: its parts, markers and label in the scene, and its per-clock-frame samples."""

    traj: Any
    visual: Any
    frames: np.ndarray  # (N,) trajectory frame at each clock frame
    tint: tuple[int, int, int] | None
    label: str
    handles: list[Any] = field(default_factory=list)
    group: Any = None
    markers: Any = None
    tcp: Any = None
    tcp_dot: Any = None
    target: Any = None
    link: Any = None
    text: Any = None
    name_tag: Any = None
    objects: list[tuple[Any, Any]] = field(default_factory=list)  # (ObjectTrack of the trajectory, scene handle)

    @property
    def legend_color(self) -> tuple[int, int, int]:
        if self.tint is not None:
            return self.tint
        return tuple(int(c) for c in np.median([p.color for p in self.visual.parts], axis=0))

    def error(self, k: int) -> float:
        r = self.traj.pos_residual
        return float(r[k]) if r is not None else float("nan")

    def tcp_pose(self, k: int) -> np.ndarray:
        """(4, 4) where the TCP marker sits at trajectory frame ``k``: the forward kinematics of the drawn model at
        the trajectory's joints under its TCP definition (arms; a composite's arm TCP, ``flange @ arm.spec.tcp``,
        which ``ee_poses`` and ``targets`` refer to), so the marker stays on the drawn robot even when a file's
        ``ee_poses`` are not its joints' FK; the trajectory's ``ee_poses[k]`` without a definition."""
        fk = self.visual.tcp_pose(k)
        return np.asarray(self.traj.ee_poses[k] if fk is None else fk, float)

    def converged(self, k: int) -> bool:
        c = self.traj.converged
        return bool(c[k]) if c is not None else True


SAME_OBJECT_M = 0.005
"""A trajectory's object whose positions stay within this of the demo's same-name object [m] (at the frames the
viewer shows) is the demo's object carried along (an arm's, a hand's) and is not drawn twice."""


def own_objects(traj: Any, demo: Any, frames: np.ndarray) -> list[Any]:
    """The objects of ``traj`` (RobotTrajectory.objects) that the demo does not already draw: every one without a
    demo, else those with no demo object of the same name or that move away from it by more than
    :data:`SAME_OBJECT_M` (a humanoid's box retargeted with the robot's shorter body). ``frames``: (N,) trajectory
    frame at each demo (clock) frame."""
    tracks = list(getattr(traj, "objects", ()) or ())
    if demo is None:
        return tracks
    own = []
    for o in tracks:
        src = next((d for d in demo.objects if d.name == o.name), None)
        if src is None:
            own.append(o)
            continue
        ok = np.ones(len(frames), bool) if src.valid is None else np.asarray(src.valid, bool).copy()
        if o.valid is not None:
            ok &= np.asarray(o.valid, bool)[frames]
        gap = np.linalg.norm(o.poses[frames][ok][:, :3, 3] - src.poses[ok][:, :3, 3], axis=1)
        if len(gap) and float(np.nanmax(gap)) > SAME_OBJECT_M:
            own.append(o)
    return own


def _kind(traj: Any) -> str:
    from rwsdk.retargeting import get_embodiment

    try:
        return str(get_embodiment(traj.embodiment).info()["kind"])
    except Exception:  # a bare Viewer fed trajectories of an unregistered embodiment: no kind shown
        return ""


def _tcp_definition(traj: Any) -> tuple[str, Any] | None:
    from rwsdk.retargeting import get_embodiment
    from rwsdk_viewer.loading import tcp_definition

    try:
        emb = get_embodiment(traj.embodiment)
    except PluginNotFoundError:  # an unregistered embodiment: the marker at its ee_poses
        return None
    return tcp_definition(emb)


class Viewer:
    """Serves ``demo`` (HOIDemo or None) and ``trajectories`` (RobotTrajectory), each drawn from its ``posed`` model.

    Args:
        posed: one :class:`rwsdk.kinematics.posed.PosedModel` per trajectory (``embodiment.posed_model(trajectory)``:
            arms, hands, humanoids and composites alike), over the trajectory's frames.
        host, port: where the viser server listens (port 0: a free port the OS picks; see :attr:`port`).
        visuals: optional :class:`~rwsdk_viewer.robot_visual.RobotVisual` per trajectory (``open_viewer`` passes them
            with the composed grippers mounted); default: built from ``posed`` with the embodiment's TCP definition
            (:func:`rwsdk_viewer.loading.tcp_definition`: the TCP marker is that TCP by the drawn model's FK).
    """

    def __init__(self, demo: Any, trajectories: list[Any], posed: list[Any], host: str = "127.0.0.1", port: int = 8080,
                 visuals: list[Any] | None = None) -> None:  # fmt: skip
        from rwsdk_viewer.demo_layer import DemoLayer, object_mesh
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
        check_bindable(host, port)
        # everything is built before the server starts: a failure here leaves nothing that looks served
        self.clock = np.asarray(demo.timestamps if demo is not None else trajectories[0].timestamps, float)
        self.time = self.clock - self.clock[0]
        meshes = [object_mesh(o) for o in demo.objects] if demo is not None else []
        if visuals is None:
            visuals = [RobotVisual(pm, tcp=_tcp_definition(t)) for t, pm in zip(trajectories, posed)]
        self._robots: list[RobotLayer] = []
        for k, (traj, visual) in enumerate(zip(trajectories, visuals)):
            kind = _kind(traj)
            frames = nearest_frames(self.clock, np.asarray(traj.timestamps, float))
            label = f"{k + 1}: {traj.embodiment}" + (f" ({kind})" if kind else "")
            self._robots.append(RobotLayer(traj, visual, frames, ROBOT_TINTS[k % len(ROBOT_TINTS)], label))
        self.demo = demo
        self._frame_camera(demo)
        self._lock = threading.Lock()
        self._focus_prev: np.ndarray | None = None
        with quiet_stdout("start"):
            import viser

            self.server = viser.ViserServer(host=host, port=port, verbose=False)
        try:
            self._build_scene(DemoLayer, meshes)
        except BaseException:
            self.stop()
            raise

    # ---------------------------------------------------------------- scene and GUI
    def _build_scene(self, demo_layer_cls: Any, meshes: list[Any]) -> None:
        server = self.server
        scene, gui = server.scene, server.gui
        scene.set_up_direction("+z")
        self.grid = scene.add_grid("/ground", width=2.0, height=2.0, cell_size=0.1, section_size=0.5)
        server.initial_camera.fov = float(FOV_RAD)
        server.initial_camera.look_at = tuple(self.camera_target)
        server.initial_camera.position = tuple(self.camera_position)
        self.groups: dict[str, Any] = {}
        self.demo_layer = None
        if self.demo is not None:
            for name in self._demo_groups(self.demo):
                node = f"hand_{name.split()[0]}" if name.endswith(" hand") else name  # DemoLayer's node names
                self.groups[name] = scene.add_frame(f"/demo/{node}", show_axes=False)
            self.demo_layer = demo_layer_cls(server, self.demo, meshes=meshes)
        for k, r in enumerate(self._robots):
            r.group = scene.add_frame(f"/robots/{k}", show_axes=False)
            r.handles = [
                scene.add_mesh_simple(f"/robots/{k}/{j}_{p.name}", p.vertices, p.faces, color=r.tint or p.color)
                for j, p in enumerate(r.visual.parts)
            ]
            r.markers = scene.add_frame(f"/markers/{k}", show_axes=False)
            r.tcp = scene.add_frame(f"/markers/{k}/tcp", axes_length=TCP_AXES_M, axes_radius=0.002, origin_radius=0.004)
            r.tcp_dot = scene.add_icosphere(
                f"/markers/{k}/tcp_error", radius=0.009, color=error_color(0.0), cast_shadow=False, receive_shadow=False
            )
            if r.traj.targets is not None:
                r.target = scene.add_frame(f"/markers/{k}/target", axes_length=TARGET_AXES_M, axes_radius=0.0015,
                                           origin_radius=0.006, origin_color=TARGET_COLOR)  # fmt: skip
                r.link = scene.add_line_segments(f"/markers/{k}/error", np.zeros((1, 2, 3), np.float32), (255, 255, 255),
                                                 thickness=2.0)  # fmt: skip
            for o in own_objects(r.traj, self.demo, r.frames):
                mesh = self._object_mesh(o)
                node = f"/robots/{k}/objects/{o.name}"
                color = r.tint or ROBOT_OBJECT_COLOR
                handle = (scene.add_icosphere(node, radius=0.02, color=color) if mesh is None
                          else scene.add_mesh_simple(node, mesh[0], mesh[1], color=color, opacity=0.85))  # fmt: skip
                r.objects.append((o, handle))
            r.name_tag = scene.add_label(f"/labels/{k}", r.label, font_screen_scale=0.8)
            self.groups[r.label] = r.group
            self.groups[f"{r.label} markers"] = r.markers
        tabs = gui.add_tab_group()
        with tabs.add_tab("time"):
            self.slider = gui.add_slider("frame", min=0, max=max(len(self.clock) - 1, 1), step=1, initial_value=0)
            self.playing = gui.add_checkbox("play", initial_value=False)
            self.follow = gui.add_checkbox("follow", initial_value=False, hint="keep the camera on the hands / body")
            self.time_text = gui.add_text("time [s]", initial_value="0.000", disabled=True)
            for r in self._robots:
                r.text = gui.add_text(r.label, initial_value="", disabled=True)
            self.plot = self._add_plot(gui) if self._robots else None
        with tabs.add_tab("legend"):
            self.toggles: dict[str, Any] = {}
            for name, color in self._legend():
                box = gui.add_checkbox(name, initial_value=True, hint=f"show / hide {name}")
                if not name.endswith("markers") and name != "labels":
                    gui.add_rgb(f"{name} colour", initial_value=color, disabled=True)
                box.on_update(lambda _e, n=name, b=box: self._set_group(n, bool(b.value)))
                self.toggles[name] = box
        self.slider.on_update(lambda _event: self._render(int(self.slider.value)))
        self._render(0)

    def _object_mesh(self, track: Any) -> tuple[np.ndarray, np.ndarray] | None:
        """A trajectory object's mesh; one stored without a mesh takes the demo's same-name object's."""
        from rwsdk_viewer.demo_layer import object_mesh

        if track.mesh is None and self.demo is not None:
            src = next((d for d in self.demo.objects if d.name == track.name), None)
            return object_mesh(src) if src is not None else None
        return object_mesh(track)

    @staticmethod
    def _demo_groups(demo: Any) -> list[str]:
        names = [f"{h.side} hand" for h in demo.hands]
        if demo.objects:
            names.append("objects")
        if demo.body is not None:
            names.append("body")
        return names

    def _legend(self) -> list[tuple[str, tuple[int, int, int]]]:
        from rwsdk_viewer.demo_layer import BODY_COLOR, HAND_COLORS, OBJECT_COLOR

        items: list[tuple[str, tuple[int, int, int]]] = []
        if self.demo is not None:
            colors = {f"{s} hand": c for s, c in HAND_COLORS.items()} | {"objects": OBJECT_COLOR, "body": BODY_COLOR}
            items += [(n, colors.get(n, (220, 220, 220))) for n in self._demo_groups(self.demo)]
        for r in self._robots:
            items.append((r.label, r.legend_color))
            items.append((f"{r.label} markers", error_color(0.0)))
        if self._robots:
            items.append(("labels", (255, 255, 255)))
        return items

    def _set_group(self, name: str, visible: bool) -> None:
        if name == "labels":
            for r in self._robots:
                r.name_tag.visible = visible
        elif name in self.groups:
            self.groups[name].visible = visible

    def set_visible(self, name: str, visible: bool) -> None:
        """Tick or untick the legend's box ``name`` (as a click in the browser does): that layer is shown or hidden."""
        if name not in self.toggles:
            raise ValidationError("Viewer.set_visible(name)", f"one of {sorted(self.toggles)}", repr(name))
        self.toggles[name].value = bool(visible)
        self._set_group(name, bool(visible))

    def _add_plot(self, gui: Any) -> Any:
        """Per-frame error [mm] of every robot against time from the start, and a spike at the current time.

        A frame without a solve (NaN error) is a gap in its robot's line, not a 0 (which reads as a perfect frame).
        uPlot breaks a line only at ``null``, and viser 1.1.1 cannot send one: ``add_uplot`` and the handle's
        ``data`` setter cast every array to float64, sent as a Float64Array, so a gap arrives as NaN; uPlot's
        linear path takes NaN for data (``!= null``), its pixel is NaN and the canvas ignores ``lineTo(NaN)``, so
        the line would be drawn straight across the unsolved frames (``spanGaps`` concerns nulls only). Each run
        of solved frames is therefore a series of its own (:func:`error_runs`, same label and colour), NaN
        elsewhere: its path starts at its first finite point and ends at its last, so the gaps stay empty. These
        series are left out of the y range (``auto: False``): uPlot seeds a series' min / max with its first
        non-null value, and a leading NaN made the whole y scale NaN (nothing drawn); the "now" series, 0 with a
        spike of the largest error, is finite and spans the range instead.
        """
        x = self.time.astype(np.float64)
        series: list[dict[str, Any]] = [{"label": "time [s]"}]
        data = [x]
        finite: list[np.ndarray] = []
        for r in self._robots:
            err = np.array([r.error(int(f)) for f in r.frames], float) * 1e3
            err[~np.isfinite(err)] = np.nan
            finite.append(err[np.isfinite(err)])
            stroke = "rgb({},{},{})".format(*r.legend_color)
            for run in error_runs(err):
                data.append(run)
                series.append({"label": f"{r.traj.embodiment} [mm]", "stroke": stroke, "width": 2, "auto": False})
        self._plot_peak = max(float(max((f.max() for f in finite if len(f)), default=0.0)), 1e-3)
        data.append(np.zeros_like(x))
        series.append({"label": "now", "stroke": "rgb(90,90,90)", "width": 1})
        self._plot_data = data
        return gui.add_uplot(tuple(data), tuple(series), title="error [mm] vs time [s] (gap: no solve)", aspect=1.6,
                             scales={"x": {"time": False}})  # fmt: skip

    # ---------------------------------------------------------------- camera
    def _focus_points(self, demo: Any, i: int | None = None) -> np.ndarray:
        """The points the camera frames: the whole body for a body demo, else the hands and the objects they
        handle (within 0.4 m of a hand), else the robots' parts; at frame ``i`` or over all frames."""
        pts: list[np.ndarray] = [np.zeros((0, 3))]
        sl = slice(None) if i is None else slice(i, i + 1)
        if demo is not None and demo.body is not None:
            b = demo.body
            ok = np.ones(demo.num_frames, bool) if b.valid is None else np.asarray(b.valid, bool)
            pts.append(b.positions[sl][ok[sl]].reshape(-1, 3))
        elif demo is not None:
            hands = [h.keypoints[sl][np.asarray(h.valid, bool)[sl]].reshape(-1, 3) for h in demo.hands]
            pts += hands
            hp = np.concatenate([np.zeros((0, 3)), *hands])
            hp = hp[np.isfinite(hp).all(axis=1)]
            for o in demo.objects:
                ok = np.ones(demo.num_frames, bool) if o.valid is None else np.asarray(o.valid, bool)
                op = o.poses[sl][ok[sl]][:, :3, 3]
                if len(hp) and len(op):
                    op = op[np.linalg.norm(op - np.median(hp, axis=0), axis=1) < 0.4]
                pts.append(op)
        allp = np.concatenate(pts)
        allp = allp[np.isfinite(allp).all(axis=1)]
        if not len(allp) and self._robots:
            k = 0 if i is None else i
            allp = np.concatenate([r.visual.poses(int(r.frames[k]))[:, :3, 3] for r in self._robots])
        return allp

    def _frame_camera(self, demo: Any) -> None:
        """Initial camera: on the focus points (the body; else the hands and their objects; else the robots), from a
        distance that fits them in the view, on the side away from the robots' bases so the arms do not hide the hands."""
        allp = self._focus_points(demo)
        if not len(allp):
            allp = np.zeros((1, 3))
        lo, hi = np.percentile(allp, 2, axis=0), np.percentile(allp, 98, axis=0)
        target = (lo + hi) / 2.0
        radius = max(float(np.linalg.norm(hi - lo)) / 2.0, 0.08)
        distance = max(1.6 * radius / np.tan(FOV_RAD / 2.0), 0.5)
        direction = np.array([0.85, -0.85, 0.0])
        bases = [np.asarray(r.visual.posed.root_poses[0])[:3, 3] - target for r in self._robots]
        bases = [b[:2] / np.linalg.norm(b[:2]) for b in bases if np.linalg.norm(b[:2]) > 0.05]
        if bases and (demo is None or demo.body is None):  # look from the azimuth farthest from every robot's base
            az = np.deg2rad(np.arange(0, 360, 15))
            cand = np.stack([np.cos(az), np.sin(az)], axis=1)
            worst = np.max(cand @ np.array(bases).T, axis=1)  # cos of the angle to the nearest base
            best = cand[int(np.argmin(worst))]
            direction = np.array([best[0], best[1], 0.0])
        direction = direction / np.linalg.norm(direction)
        direction = np.array([direction[0] * 0.75, direction[1] * 0.75, 0.66])
        self.camera_target = target
        self.camera_position = target + distance * direction / np.linalg.norm(direction)

    def _focus(self, i: int) -> np.ndarray | None:
        pts = self._focus_points(self.demo, i) if self.demo is not None else np.zeros((0, 3))
        if not len(pts) and self._robots:
            r = self._robots[0]
            return np.asarray(r.traj.ee_poses[int(r.frames[i])][:3, 3], float)
        return np.median(pts, axis=0) if len(pts) else None

    def _follow(self, i: int) -> None:
        focus = self._focus(i)
        if focus is None:
            return
        if self._focus_prev is not None:
            shift = focus - self._focus_prev
            for client in self.server.get_clients().values():
                # the browser keeps the camera's offset to its target when the position is set: setting look_at as
                # well moved the target twice
                client.camera.position = np.asarray(client.camera.position) + shift
        self._focus_prev = focus

    # ---------------------------------------------------------------- time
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
            for r in self._robots:
                k = int(r.frames[i])
                for h, T in zip(r.handles, r.visual.poses(k)):
                    h.position, h.wxyz = T[:3, 3], matrix_to_quat_wxyz(T[:3, :3])
                tcp = r.tcp_pose(k)
                r.tcp.position, r.tcp.wxyz = tcp[:3, 3], matrix_to_quat_wxyz(tcp[:3, :3])
                err, ok = r.error(k), r.converged(k)
                r.tcp_dot.position = tcp[:3, 3]
                r.tcp_dot.color = error_color(err, ok)
                if r.target is not None:
                    tgt = np.asarray(r.traj.targets[k], float)
                    if np.isfinite(tgt).all():
                        r.target.visible = r.link.visible = True
                        r.target.position, r.target.wxyz = tgt[:3, 3], matrix_to_quat_wxyz(tgt[:3, :3])
                        r.link.points = np.array([[tcp[:3, 3], tgt[:3, 3]]], np.float32)
                    else:
                        r.target.visible = r.link.visible = False
                for o, handle in r.objects:
                    handle.visible = o.valid is None or bool(o.valid[k])
                    if handle.visible:
                        handle.position, handle.wxyz = o.poses[k][:3, 3], matrix_to_quat_wxyz(o.poses[k][:3, :3])
                root = np.asarray(r.visual.posed.root_poses[k], float)[:3, 3]
                r.name_tag.position = root + np.array([0.0, 0.0, LABEL_LIFT_M])
                flags = [] if ok else ["not converged"]
                if r.traj.limit_violation is not None and bool(r.traj.limit_violation[k]):
                    flags.append("joint limit")
                if r.traj.self_collision is not None and bool(r.traj.self_collision[k]):
                    flags.append("self-collision")
                shown = f"error {err * 1e3:.2f} mm" if np.isfinite(err) else "no solve"
                r.text.value = shown + (f"; {', '.join(flags)}" if flags else "; converged")
            if self.plot is not None:
                now = np.zeros(len(self.clock))
                now[i] = self._plot_peak
                self._plot_data[-1] = now
                self.plot.data = tuple(self._plot_data)
            self.time_text.value = f"{self.time[i]:.3f}"
            if self.follow.value:
                self._follow(i)
            else:
                self._focus_prev = None

    def play_forever(self, stop: threading.Event | None = None) -> None:
        """Serve until ``stop`` is set (or Ctrl-C); advances the slider at the demo's rate while "play" is ticked."""
        stop = stop or threading.Event()
        dt = float(np.median(np.diff(self.clock))) if len(self.clock) > 1 else 0.1
        try:
            while not stop.wait(dt):
                if self.playing.value:
                    self.slider.value = (int(self.slider.value) + 1) % len(self.clock)
        finally:
            self.stop()

    def stop(self) -> None:
        server = getattr(self, "server", None)
        if server is not None:
            with quiet_stdout("stop"):
                server.stop()
