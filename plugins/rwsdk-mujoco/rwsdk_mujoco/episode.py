"""Running one trajectory through a :class:`rwsdk_mujoco.scene.Scene`: physics or kinematic replay.

Physics: the servo targets move linearly between trajectory frames (one frame = round(dt / timestep)
steps). Hold segments come from the demo's ``hold`` segments (or, without a demo, from gripper
closure >= 0.5). A grasp is *established* at the first frame of a hold segment where the gripper
command has reached ``closed_at``, in physics mode the driven finger joints have stopped closing (all
slower than ``settle_speed``: a linkage gripper takes a few tenths of a second to close on the object and
pulls it into place meanwhile) and the object is within ``grasp_radius`` of the TCP; from then on,
until the segment ends and while the gripper command stays closed (>= ``closed_at``), the object must stay within
``drop_tol`` of its TCP-relative position at establishment, else it was dropped (once the command opens, the
object leaving the jaws is the release: a trajectory may open a frame or two before the demo's hold ends). In
physics mode a carried object is set down in closed loop (:mod:`rwsdk_mujoco.setdown`; ``setdown_speed=0``
plays the set-down open loop, as planned; a scene without ``finger_dofs``, whose arm columns it cannot tell
apart, is played open loop too). In ``weld`` mode the weld constraint of the object is switched on
at establishment (relative pose = the current one) and off at the end of the segment.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rwsdk_mujoco.scene import Scene


@dataclass(frozen=True)
class Tolerances:
    """Success and event thresholds [m, rad]."""

    pos_tol: float = 0.03
    tilt_tol: float = 0.5  # angle between the final and the demo's final object z axis (upright check)
    rot_tol: float | None = None  # full rotation error bound; None: reported, not checked (fingers may re-align it)
    hold_rot_tol: float | None = None  # [rad] rotation bound vs the human's object at the end of each hold (rwsdk_mujoco.follow)
    lift_ratio: float = 0.5  # a held object the human lifted must rise by at least this fraction of the human's rise
    drop_tol: float = 0.03
    slip_tol: float = 0.002
    closed_at: float = 0.95
    grasp_extra: float = 0.02  # grasp radius = object half extent + this
    settle_speed: float = 0.5  # [rad/s or m/s] the fingers count as closed when every driven one moves slower
    # (they close at 1-4 rad/s; a held box still lets the Robotiq's massless linkage jitter at 0.05-0.3 rad/s)
    setdown_speed: float = 0.03  # [m/s] closed-loop set-down (rwsdk_mujoco.setdown): lowering speed while waiting at a
    # release for the carried object to touch down; 0: the set-down is played open loop, as planned
    setdown_depth: float = 0.05  # [m] the most the set-down lowers the TCP below the plan while waiting
    setdown_touch: float = 0.25  # normal force on a support, as a fraction of the object's weight, that counts as resting
    setdown_ramp: float = 1.0  # [s] the set-down's in-jaw correction blends in over this long after the carry's peak


@dataclass
class Trace:
    """Per-frame record of a replay: TCP (T, 4, 4), object poses (T, 4, 4), events."""

    tcp: np.ndarray
    obj: np.ndarray | None
    penetration: float
    contact_events: int
    slip_events: int
    dropped_at: int | None
    grasp_frames: list[int]
    others: dict[str, np.ndarray] = field(default_factory=dict)  # free bystander objects: name -> (T, 3) positions
    setdown: list[dict[str, float | int | str]] = field(default_factory=list)  # rwsdk_mujoco.setdown.SetDownEvent per carry


def _pose(xpos: np.ndarray, xmat: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = xmat.reshape(3, 3), xpos
    return T


def tcp_pose(scene: Scene) -> np.ndarray:
    """(4, 4) TCP pose in A from the current MjData."""
    d = scene.data
    return _pose(d.site_xpos[scene.tcp_site], d.site_xmat[scene.tcp_site])


def body_pose(scene: Scene, body: int) -> np.ndarray:
    """(4, 4) pose in A of body ``body`` from the current MjData."""
    d = scene.data
    return _pose(d.xpos[body], d.xmat[body])


def set_joint_positions(scene: Scene, q: np.ndarray) -> None:
    """Write trajectory row ``q`` (n,) into qpos and the servo targets (a shorter row sets its leading columns)."""
    for c, adr in scene.qpos_of_column.items():
        if c >= len(q):
            continue
        scene.data.qpos[adr] = q[c]
        scene.data.ctrl[scene.columns[c]] = q[c]
    for aid, driver, mult, off in scene.mimic:
        value = mult * scene.data.ctrl[driver] + off
        scene.data.ctrl[aid] = value
        scene.data.qpos[scene.model.jnt_qposadr[scene.model.actuator_trnid[aid, 0]]] = value


def _contacts(scene: Scene, touch: tuple[np.ndarray, np.ndarray] | None) -> tuple[float, set[tuple[int, int]]]:
    """Deepest penetration [m] over the current contacts and the (geom1, geom2) pairs of those between an object
    geom and a robot geom; ``touch`` = (object geom mask, robot geom mask), both (ngeom,) bool, or None (no pairs)."""
    d = scene.data
    if d.ncon == 0:
        return 0.0, set()
    con = d.contact
    pen = max(0.0, -float(con.dist.min()))
    if touch is None:
        return pen, set()
    obj, robot = touch
    g1, g2 = con.geom1, con.geom2
    hit = (obj[g1] & robot[g2]) | (obj[g2] & robot[g1])
    return pen, set(zip(g1[hit].tolist(), g2[hit].tolist()))


def _touch_masks(scene: Scene, obj_body: int) -> tuple[np.ndarray, np.ndarray]:
    """(object geom mask, robot geom mask), each (ngeom,) bool, for :func:`_contacts`."""
    body = scene.model.geom_bodyid
    return body == obj_body, np.isin(body, np.fromiter(scene.robot_bodies, int, len(scene.robot_bodies)))


def run_physics(scene: Scene, q: np.ndarray, t: np.ndarray, hold: np.ndarray, gripper: np.ndarray, weld: bool,
                tol: Tolerances, half_extent: float, on_frame: Callable[[int], None] | None = None) -> Trace:  # fmt: skip
    """Replay ``q`` (T, n) at times ``t`` (T,) [s]; ``hold`` (T,) bool hold-segment frames; ``gripper`` (T,) in [0, 1].

    ``on_frame(k)`` is called after frame k is simulated (rendering hooks in here).
    """
    import mujoco

    m, d = scene.model, scene.data
    name = scene.target
    obj_body, _, eq = scene.objects[name] if name else (None, None, -1)
    others = [(n, b) for n, (b, adr, _) in scene.objects.items() if n != name and adr >= 0]  # free bystanders
    n = len(t)
    tcp = np.empty((n, 4, 4))
    obj = np.empty((n, 4, 4)) if obj_body is not None else None
    other_pos = {o: np.empty((n, 3)) for o, _ in others}
    set_joint_positions(scene, q[0])
    mujoco.mj_forward(m, d)
    pen, events, slips, dropped, grasps = 0.0, 0, 0, None, []
    held_rel: np.ndarray | None = None
    prev_pairs: set[tuple[int, int]] = set()
    prev_rel = None
    cols = sorted(scene.columns)
    acts = np.array([scene.columns[c] for c in cols], int)
    tau = scene.servo_tau[acts]  # [s] kv / kp: ctrl = q_ref + tau * qd_ref is PD with velocity feed-forward
    touch = None if obj_body is None else _touch_masks(scene, obj_body)
    d_ctrl = d.ctrl  # a view of MjData's buffer, taken once: the step loop below is the replay's hot path
    fingers = list(scene.finger_dofs)
    sd = None
    if not weld and obj_body is not None and fingers and tol.setdown_speed > 0.0:  # fingers: tells arm columns apart
        from rwsdk_mujoco.setdown import SetDown

        sd = SetDown(scene, q, t, hold, gripper, cols, obj_body, tol.setdown_speed, tol.setdown_depth, tol.setdown_touch,
                     tol.setdown_ramp)  # fmt: skip
    prev = q[0, cols]  # the servo targets the last frame ended on (the trajectory's, or the set-down's correction)

    def wait_step(target: np.ndarray, steps: int) -> None:  # the set-down waiting at a release
        nonlocal prev
        d_ctrl[acts] = target
        for _ in range(steps):
            mujoco.mj_step(m, d)
        prev = target

    for k in range(n):
        if k > 0:
            q1 = q[k, cols]
            if sd is not None:
                sd.wait_before(k, wait_step)
                row = sd.target_row(k)
                q1 = q1 if row is None else row
            steps = max(1, round((t[k] - t[k - 1]) / m.opt.timestep))
            q0, prev = prev, q1
            a = (np.arange(1, steps + 1) / steps)[:, None]
            ctrl = np.tile(d.ctrl, (steps, 1))
            ctrl[:, acts] = (1 - a) * q0 + a * q1 + tau * (q1 - q0) / (t[k] - t[k - 1])
            for aid, driver, mult, off in scene.mimic:  # mimic finger joints follow their driver's target
                ctrl[:, aid] = mult * ctrl[:, driver] + off
            for row in ctrl:
                d_ctrl[:] = row
                mujoco.mj_step(m, d)
        tcp[k] = tcp_pose(scene)
        if sd is not None:
            sd.after_frame(k)
        if on_frame is not None:
            on_frame(k)
        if obj_body is None:
            continue
        obj[k] = body_pose(scene, obj_body)
        for o, b in others:
            other_pos[o][k] = d.xpos[b]
        p, pairs = _contacts(scene, touch)
        pen, events, prev_pairs = max(pen, p), events + len(pairs - prev_pairs), pairs
        rel = tcp[k, :3, :3].T @ (obj[k, :3, 3] - tcp[k, :3, 3])  # object position in the TCP frame
        if not hold[k]:
            if held_rel is not None and weld:
                d.eq_active[eq] = 0
            held_rel, prev_rel = None, None
            continue
        settled = weld or not fingers or float(np.abs(d.qvel[fingers]).max()) < tol.settle_speed
        if held_rel is None and dropped is None and gripper[k] >= tol.closed_at and settled:
            if np.linalg.norm(rel) <= half_extent + tol.grasp_extra:
                held_rel, prev_rel = rel, rel
                grasps.append(k)
                if sd is not None:
                    sd.grasped(k)
                if weld:
                    _activate_weld(scene, eq, obj_body)
        elif held_rel is not None:
            slips += int(np.linalg.norm(rel - prev_rel) > tol.slip_tol)
            prev_rel = rel
            if dropped is None and gripper[k] >= tol.closed_at and np.linalg.norm(rel - held_rel) > tol.drop_tol:
                dropped = k
    if weld and eq >= 0:
        d.eq_active[eq] = 0
    record = [] if sd is None else [e.as_dict() for e in sd.events()]
    return Trace(tcp, obj, pen, events, slips, dropped, grasps, other_pos, record)


def _activate_weld(scene: Scene, eq: int, obj_body: int) -> None:
    """Switch weld ``eq`` (ee body -> object) on, holding the current relative pose."""
    import mujoco

    m, d = scene.model, scene.data
    T_ee, T_obj = body_pose(scene, scene.ee_body), body_pose(scene, obj_body)
    rel = np.linalg.solve(T_ee, T_obj)  # MuJoCo weld relpose: body2 (object) pose in the body1 (ee) frame
    m.eq_data[eq, :3] = 0.0
    m.eq_data[eq, 3:6] = rel[:3, 3]
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rel[:3, :3].ravel()))
    m.eq_data[eq, 6:10] = quat
    m.eq_data[eq, 10] = 1.0
    d.eq_active[eq] = 1


def run_kinematic(scene: Scene, q: np.ndarray, on_frame: Callable[[int], None] | None = None) -> Trace:
    """Set each row of ``q`` (T, n) directly and record the TCP; contacts give the penetration."""
    import mujoco

    tcp = np.empty((len(q), 4, 4))
    pen = 0.0
    for k, row in enumerate(q):
        set_joint_positions(scene, row)
        mujoco.mj_forward(scene.model, scene.data)
        tcp[k] = tcp_pose(scene)
        pen = max(pen, _contacts(scene, None)[0])
        if on_frame is not None:
            on_frame(k)
    return Trace(tcp, None, pen, 0, 0, None, [])


def bystanders(sc: Any, trace: Any, demo: Any) -> tuple[dict[str, dict[str, Any]], tuple[str, ...]]:
    """The replay's objects other than its target: ``{name: {"body": "free" | "fixed", "displacement": m}}`` (how far
    each free one moved from its start, from ``trace.others``), and the demo's objects the scene left out."""
    others = {}
    for name, (_, adr, _) in sc.objects.items():
        if name == sc.target:
            continue
        moved = 0.0 if adr < 0 else float(np.linalg.norm(trace.others[name] - trace.others[name][0], axis=1).max())
        others[name] = {"body": "free" if adr >= 0 else "fixed", "displacement": moved}
    return others, tuple(o.name for o in demo.objects if o.name not in sc.objects)
