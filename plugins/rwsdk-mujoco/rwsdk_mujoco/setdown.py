"""Closed-loop set-down: put a carried object down as it sits in the jaws, not as the plan thought it would.

An open-loop replay moves the TCP exactly as the trajectory says. The trajectory was planned for the object sitting
in the jaws where the grasp put it; when it turned or slid in the jaws during the lift and the carry (10-15 deg and
1-3 cm on the real TACO roller), it comes down tilted: one edge meets the table early and the arm presses it on
(sawyer: pushed 3 cm in the jaws), or it rests on that edge when the fingers open and rocks flat, 3-5 cm from where
the human put it (kinova_gen3). For each hold run in which a grasp was established and the planned TCP rises by more
than :data:`LIFT_MIN` (a carry; a push along the table is left alone), over its final descent (from the last frame
the planned TCP is :data:`DESCENT` of the carry's rise up):

- *follow the object in the jaws*: ``R0``, the object's pose in the TCP frame when the grasp was established (the
  object still resting where the human's was), is what the plan assumes; ``R``, its pose in the TCP frame at the
  start of the descent, is where it sits now; the TCP target becomes ``P(k) R0 R^-1`` (``P(k)`` the planned TCP),
  so the object as it sits goes where the plan would have put it, blended in over ``ramp`` [s] (smoothstep).
  ``R`` is measured once: measured every frame it feeds back (turning the gripper about its closing axis lets the
  object pivot in the pads, which asks for more turn: tried, it ran away on sawyer). An arm with fewer than
  :data:`FULL_POSE_DOF` joints corrects the position only;
- *touch*: once the object presses on a support (a contact with any geom that is neither the robot's nor the
  object's: the table, another object) with more than ``touch`` x its weight, the correction is frozen and the TCP
  never goes lower than it is then (the retreat rises with the plan);
- *wait*: at the first frame the gripper command opens, if the object has not touched a support yet, the trajectory
  waits there (the fingers stay closed) while the TCP goes down at ``speed`` until it touches one (at most ``depth``
  lower: beyond it the fingers open where they are), then the fingers open as planned.

Pressing a touching, tilted object further to level it was tried and not kept: the roller slid up in the jaws
(kinova_gen3: 1.3 cm for 9 mm of press) instead of turning flat. Target poses become joint targets by a few damped
least-squares steps from the planned configuration on a kinematics-only copy of the scene's data (the physics state
is read, never written). What happened per hold run is returned as :class:`SetDownEvent` records (the report's
``setdown``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from rwsdk_mujoco.scene import Scene

LIFT_MIN = 0.02  # [m] a planned TCP rising less than this during a hold pushes or slides the object: no set-down
DAMPING = 1e-4  # damped least squares: J^T (J J^T + DAMPING I)^-1
IK_STEPS = 3  # damped least-squares steps per target (corrections are a few cm / 0.3 rad: 3 steps reach < 0.1 mm)
DESCENT = 0.8  # the final descent starts at the last frame the planned TCP is this fraction of the carry's rise up
FULL_POSE_DOF = 6  # arms with at least this many joints also correct the orientation


@dataclass(frozen=True)
class SetDownEvent:
    """What the set-down of one hold run did.

    Attributes:
        start, end: the hold run (trajectory frames, inclusive).
        from_frame: the planned TCP's highest frame in the run (the correction starts after it).
        correction_pos, correction_rot: [m], [rad] the largest TCP correction commanded (object in the jaws).
        touch_frame: first frame (after ``from_frame``) where the object pressed on a support; -1: none.
        touch_force: [N] normal force on the supports then.
        release_frame: first frame the gripper command opens after ``from_frame``; -1: it never opens.
        waited_s: [s] simulated time the trajectory waited at the release for the object to touch down.
        lowered: [m] how much lower than its target the TCP went while waiting.
        reason: why the run was left open loop ("" when it was not).
    """

    start: int
    end: int
    from_frame: int = -1
    correction_pos: float = 0.0
    correction_rot: float = 0.0
    touch_frame: int = -1
    touch_force: float = 0.0
    release_frame: int = -1
    waited_s: float = 0.0
    lowered: float = 0.0
    reason: str = ""

    def as_dict(self) -> dict[str, float | int | str]:
        return dataclasses.asdict(self)


@dataclass
class _Run:
    start: int
    end: int
    peak: int
    release: int
    t_peak: float
    rel0: np.ndarray | None = None  # (4, 4) object pose in the TCP frame at the grasp
    rel: np.ndarray | None = None  # (4, 4) object pose in the TCP frame at the start of the descent
    frozen: np.ndarray | None = None  # (4, 4) world-frame correction kept after the touch
    z_floor: float | None = None  # [m] the TCP goes no lower than this once the object touched down
    touch_frame: int = -1
    touch_force: float = 0.0
    waited: float = 0.0
    lowered: float = 0.0
    max_pos: float = 0.0
    max_rot: float = 0.0


def _pose(xpos: np.ndarray, xmat: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = xmat.reshape(3, 3), xpos
    return T


def _smooth(u: float) -> float:
    u = min(1.0, max(0.0, u))
    return u * u * (3.0 - 2.0 * u)


class SetDown:
    """The set-down of :func:`rwsdk_mujoco.episode.run_physics` (see the module doc).

    Args:
        scene: the replay's scene (its ``data`` is the physics state; a separate MjData does the kinematics).
        q: (T, n) trajectory; ``t`` (T,) [s]; ``hold`` (T,) bool; ``gripper`` (T,) command in [0, 1].
        cols: the trajectory columns the servos follow (sorted); ``obj_body``: the object's body id.
        speed: [m/s] lowering speed while waiting at a release; ``depth``: [m] the most it lowers;
        touch: fraction of the object's weight that, as normal force on the supports, counts as resting on one;
        ramp: [s] the correction's blend-in time after the planned peak.
    """

    def __init__(self, scene: Scene, q: np.ndarray, t: np.ndarray, hold: np.ndarray, gripper: np.ndarray,
                 cols: list[int], obj_body: int, speed: float, depth: float, touch: float, ramp: float) -> None:  # fmt: skip
        import mujoco

        self.scene, self.q, self.t, self.cols, self.obj_body = scene, q, t, cols, obj_body
        m = scene.model
        weight = float(m.body_subtreemass[obj_body]) * float(np.linalg.norm(m.opt.gravity))
        self.speed, self.depth, self.touch_force, self.ramp = float(speed), float(depth), float(touch) * weight, float(ramp)
        self._kin = mujoco.MjData(m)
        self._planned: dict[int, np.ndarray] = {}
        finger = set(scene.finger_dofs)
        dof_of_qpos = {int(m.jnt_qposadr[j]): int(m.jnt_dofadr[j]) for j in range(m.njnt)}
        self._arm = [i for i, c in enumerate(cols) if dof_of_qpos.get(scene.qpos_of_column[c], -1) not in finger]
        self._arm_dofs = np.array([dof_of_qpos[scene.qpos_of_column[cols[i]]] for i in self._arm], int)
        self._full_pose = len(self._arm) >= FULL_POSE_DOF
        body = m.geom_bodyid
        robot = np.isin(body, np.fromiter(scene.robot_bodies, int, len(scene.robot_bodies)))
        self._obj_geom = body == obj_body
        self._support = ~robot & ~self._obj_geom
        self._force = np.zeros(6)
        self.runs: list[_Run] = []
        self.skipped: list[SetDownEvent] = []
        from rwsdk_mujoco.follow import hold_runs

        g = np.asarray(gripper, float)
        for a, b in hold_runs(np.asarray(hold, bool)):
            z = np.array([self.planned(k)[2, 3] for k in range(a, b + 1)])
            if z.max() - z[0] <= LIFT_MIN:
                self.skipped.append(SetDownEvent(a, b, reason=f"not a carry: the planned TCP rises {z.max() - z[0]:.3f} m"))
                continue
            top = a + int(np.argmax(z))
            opens = [k for k in range(top + 1, len(g)) if g[k] < g[k - 1] - 1e-9]
            last = min(opens[0], b) if opens else b
            high = z[: last - a + 1] >= z[0] + DESCENT * (z.max() - z[0])
            peak = a + int(np.flatnonzero(high)[-1])  # the final descent starts here
            self.runs.append(_Run(a, b, peak, opens[0] if opens else -1, float(t[peak])))

    # --- kinematics of the plan ----------------------------------------------------------------------

    def _fk(self, qrow: np.ndarray) -> np.ndarray:
        import mujoco

        m, d = self.scene.model, self._kin
        for i, c in enumerate(self.cols):
            d.qpos[self.scene.qpos_of_column[c]] = qrow[i]
        mujoco.mj_kinematics(m, d)
        return _pose(d.site_xpos[self.scene.tcp_site], d.site_xmat[self.scene.tcp_site])

    def planned(self, k: int) -> np.ndarray:
        """(4, 4) the planned TCP pose at frame ``k`` (the trajectory's own joint values)."""
        if k not in self._planned:
            self._planned[k] = self._fk(self.q[k, self.cols])
        return self._planned[k]

    def targets(self, k: int, target: np.ndarray) -> np.ndarray:
        """(len(cols),) servo targets putting the TCP at ``target`` (4, 4), from frame ``k``'s planned configuration
        (damped least squares over the arm joints, fingers as planned; position only on an arm under 6 joints)."""
        import mujoco

        m = self.scene.model
        qrow = self.q[k, self.cols].astype(float).copy()
        jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        rows = slice(0, 6) if self._full_pose else slice(0, 3)
        for _ in range(IK_STEPS):
            cur = self._fk(qrow)
            err = np.r_[target[:3, 3] - cur[:3, 3], Rotation.from_matrix(target[:3, :3] @ cur[:3, :3].T).as_rotvec()][rows]
            if np.linalg.norm(err) < 1e-5:
                break
            mujoco.mj_comPos(m, self._kin)
            mujoco.mj_jacSite(m, self._kin, jacp, jacr, self.scene.tcp_site)
            J = np.vstack([jacp, jacr])[rows][:, self._arm_dofs]
            qrow[self._arm] += J.T @ np.linalg.solve(J @ J.T + DAMPING * np.eye(len(err)), err)
        return qrow

    # --- the physics state ---------------------------------------------------------------------------

    def _rel(self) -> np.ndarray:
        """(4, 4) the object's pose in the simulated TCP frame now."""
        d, sc = self.scene.data, self.scene
        tcp = _pose(d.site_xpos[sc.tcp_site], d.site_xmat[sc.tcp_site])
        return np.linalg.solve(tcp, _pose(d.xpos[self.obj_body], d.xmat[self.obj_body]))

    def support_force(self) -> float:
        """[N] total normal force between the object and its supports in the current physics state."""
        import mujoco

        d = self.scene.data
        if d.ncon == 0:
            return 0.0
        g1, g2 = d.contact.geom1, d.contact.geom2
        on = np.flatnonzero((self._obj_geom[g1] & self._support[g2]) | (self._obj_geom[g2] & self._support[g1]))
        total = 0.0
        for i in on:
            mujoco.mj_contactForce(self.scene.model, d, int(i), self._force)
            total += float(self._force[0])
        return total

    # --- the closed loop -----------------------------------------------------------------------------

    def grasped(self, k: int) -> None:
        """A grasp was established at frame ``k``: remember where the object sits in the jaws."""
        for r in self.runs:
            if r.start <= k <= r.end and r.rel0 is None:
                r.rel0 = self._rel()

    def _correction(self, r: _Run, k: int) -> np.ndarray:
        """(4, 4) world-frame correction C: the TCP target is ``C @ planned(k)``. The object's pose in the jaws is
        measured once, at the first frame of the descent (measuring it every frame feeds back: a gripper turned
        about its closing axis lets the object pivot in the pads, which asks for more turn)."""
        if r.frozen is not None:
            return r.frozen
        if r.rel0 is None:  # no grasp in this run: nothing to correct (_run_at never asks)
            return np.eye(4)
        if r.rel is None:
            r.rel = self._rel()
        P = self.planned(k)
        full = P @ r.rel0 @ np.linalg.inv(r.rel) @ np.linalg.inv(P)
        w = _smooth((float(self.t[k]) - r.t_peak) / self.ramp) if self.ramp > 0 else 1.0
        C = np.eye(4)
        if self._full_pose:
            C[:3, :3] = Rotation.from_rotvec(w * Rotation.from_matrix(full[:3, :3]).as_rotvec()).as_matrix()
            C[:3, 3] = (P[:3, 3] + w * (full[:3, :3] @ P[:3, 3] + full[:3, 3] - P[:3, 3])) - C[:3, :3] @ P[:3, 3]
        else:
            C[:3, 3] = w * (P[:3, :3] @ (r.rel0[:3, 3] - r.rel[:3, 3]))
        return C

    def _run_at(self, k: int) -> _Run | None:
        for r in self.runs:
            if r.rel0 is not None and k > r.peak and (r.release < 0 or k <= r.release or r.z_floor is not None):
                return r
        return None

    def _down(self, f: float) -> bool:
        """The object rests on a support: it presses on one with more than ``touch`` x its weight."""
        return f > self.touch_force

    def target_row(self, k: int) -> np.ndarray | None:
        """Servo targets (len(cols),) for frame ``k`` (None: the trajectory's own)."""
        r = self._run_at(k)
        if r is None:
            return None
        target = self._correction(r, k) @ self.planned(k)
        if r.z_floor is not None:
            target[2, 3] = max(r.z_floor, target[2, 3])
        P = self.planned(k)
        r.max_pos = max(r.max_pos, float(np.linalg.norm(target[:3, 3] - P[:3, 3])))
        r.max_rot = max(r.max_rot, float(np.linalg.norm(Rotation.from_matrix(target[:3, :3] @ P[:3, :3].T).as_rotvec())))
        return self.targets(k, target)

    def after_frame(self, k: int) -> None:
        """After frame ``k`` was simulated: a touch freezes the correction and the TCP's height (its floor)."""
        for r in self.runs:
            if r.rel0 is None or r.z_floor is not None or k <= r.peak or (r.release >= 0 and k >= r.release):
                continue
            f = self.support_force()
            if self._down(f):
                r.frozen = self._correction(r, k)
                r.z_floor = float(self.scene.data.site_xpos[self.scene.tcp_site][2])
                r.touch_frame, r.touch_force = k, f

    def wait_before(self, k: int, step: Callable[[np.ndarray, int], None]) -> None:
        """Before frame ``k``: if it is a release frame and its object has not touched down, hold frame ``k - 1``'s
        target (the fingers closed) and lower the TCP at ``speed`` until the object presses on a support (or ``depth``
        is reached). ``step(targets, nsteps)`` runs the physics with those servo targets."""
        for r in self.runs:
            if r.release != k or r.rel0 is None or r.z_floor is not None:
                continue
            chunk = 5  # physics steps between touch checks (10 ms at the scene's 2 ms step)
            dt = chunk * self.scene.model.opt.timestep
            C = self._correction(r, k - 1)
            base = C @ self.planned(k - 1)
            f = self.support_force()
            while not self._down(f) and r.lowered < self.depth:
                r.lowered = min(self.depth, r.lowered + self.speed * dt)
                target = base.copy()
                target[2, 3] -= r.lowered
                step(self.targets(k - 1, target), chunk)
                r.waited += dt
                f = self.support_force()
            r.frozen = C.copy()
            r.frozen[2, 3] -= r.lowered
            r.z_floor = float(self.scene.data.site_xpos[self.scene.tcp_site][2])
            if self._down(f):
                r.touch_frame, r.touch_force = k - 1, f

    def events(self) -> list[SetDownEvent]:
        """One record per hold run (the runs left open loop say why)."""
        out = list(self.skipped)
        for r in self.runs:
            why = "" if r.rel0 is not None else "no grasp established in the run"
            out.append(SetDownEvent(r.start, r.end, r.peak, r.max_pos, r.max_rot, r.touch_frame, r.touch_force, r.release,
                                    r.waited, r.lowered, why))  # fmt: skip
        return sorted(out, key=lambda e: e.start)
