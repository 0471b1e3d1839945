"""Physical replay of dexterous hands and arm + hand composites: fingers close on the object, friction holds it.

The scene is :mod:`rwsdk_mujoco.hand_scene` (a floating hand on a force-limited 6-DoF wrist that follows the
retargeted palm, or the composite's arm carrying its hand); the object is a free body from its mesh, never welded
to the hand (``mode="weld"`` is the explicit alternative, as for arms). The replay itself is the arms'
(:func:`rwsdk_mujoco.episode.run_physics`), judged the same way (:mod:`rwsdk_mujoco.follow`).

*Palm clearance*: a robot palm is thicker than the human's, so the retargeted palm (at the human's wrist) sits inside
the object: 15-36 mm into the TACO roller for all five hands, 10-20 mm after contact-aware retargeting, while the
human's own hand mesh enters it by at most 6 mm (measured against the mesh and against its convex pieces alike). A
position-servoed palm 2 cm inside the roller shoves it away. So on the frames around each hold the wrist is moved
out along the mean contact normal until the palm's collision geometry (the bodies welded to the palm) clears the
object placed at the human's pose relative to the planned hand (:func:`palm_clearance`; reported as
``palm_clearance_max_m``); a composite's arm re-solves its IK for the moved palm, warm-started (:func:`_arm_resolve`).

*Hold frames*: the demo's ``hold`` segments of the target when it has them; else the human's contact frames: the
thumb tip and at least one other fingertip of the human hand within :data:`HOLD_CONTACT` of the object's surface
(the demo's keypoints against the object's tracked mesh), gaps of up to :data:`GAP_FRAMES` frames filled.

*Grasp closure step* (``squeeze``, the hand spec's ``[sim].squeeze``, :mod:`rwsdk.embodiments.hand.sim`): the
retargeted fingers reproduce the human's fingertip positions, which puts the robot's fingertips on the object's
surface at best, and a position servo aimed at a point on the surface pushes with no force. So on each hold frame
each flexion joint of a finger whose human fingertip touches the object (within :data:`HOLD_CONTACT`) is aimed
``squeeze`` rad further towards closure (ramped in and out over :data:`RAMP_FRAMES` frames, clipped into the joint
limits); the servo's torque limit (``finger_force``) then bounds the grip, as a force-limited real hand grips. Over
the :data:`RELEASE_FRAMES` frames after a hold the same joints are driven to the open hand (the rest pose: the
release; without it the retargeted fingers, which follow the human's as the hand withdraws, hooked the TACO
roller's handle and lifted it off the table again). A
joint's closing direction is the sign with which it moves its fingertip along the palm normal at the open hand (the
side the fingers flex to: the spec's wrist x axis); joints that move their tip mostly sideways (abduction) are not
driven (the thumb too: its closing direction is the palm normal, :data:`THUMB_OPPOSITION` 0; adding the direction
to the other fingertips was measured to turn the roller more on TACO). The report says how much was added where
(``ReplayReport.hand``).

*Object following* (:func:`object_following`): a robot hand holds the object rigidly where the human's hand
re-grasps it (on TACO the human's roller turns 0.36-0.57 rad and moves 3-6 cm relative to the retargeted palm between
the grasp and the end of the hold, most of it while it is set down), and it catches it turned in the grasp (the
fingers close while the human tilts the roller ~1 rad in 0.2 s). So the plan is replayed once as it is, the object's
pose relative to the commanded grasp centre is read at the grasp (once: measured, not tracked), and the replay that
is judged drives the wrist (a composite: the arm, warm-started IK) so the object, held that way, goes where the
human's went, blended in over :data:`FOLLOW_RAMP` frames after the grasp and out over the release; a grasp that
caught the object more than :data:`FOLLOW_MAX` from the human's is left as it is. This is the set-down correction
of the arms (:mod:`rwsdk_mujoco.setdown`) over the whole hold. A force-limited grasp lets the object turn and slide
as the hand carries it, after that one reading (on TACO Ability 1.2 cm / 0.37 rad, Shadow 4.4 cm / 0.31 rad,
Allegro at 5 N m 3.7 cm / 0.64 rad off the human's roller at the end of the hold), so :data:`FOLLOW_PASSES` - 1
more followed replays (not judged) each correct the targets by how the object then sat in the grasp, frame by frame
(:func:`refollow`): 0.2-1.1 cm / 0.02-0.08 rad for the four hands that hold it. The judged replay is open loop
as before: the wrist servos get the corrected targets, the object is free, the fingers are force-limited.
Reported: ``hand["object_following"]``.

*Judgement*: as for arms (:mod:`rwsdk_mujoco.follow`: grasp established, no drop, each hold followed within
``pos_tol`` / ``hold_rot_tol`` and lifted where the human lifted), with two differences. A drop is the object moving
``drop_tol`` further from where the *plan* holds it than at the grasp (:func:`dropped_from_plan`), not from a fixed
pose in the hand: the human re-grasps during the hold. And the final pose after the release is reported
(``hand["set_down"]``, ``object_pos_error``), not judged: the human's hand goes down to the table beside the roller
after letting go, where a larger robot hand may knock it.
"""

from __future__ import annotations

import dataclasses
import itertools
from typing import Any

import numpy as np

from rwsdk.errors import ValidationError
from rwsdk_mujoco.report import ReplayReport

HOLD_CONTACT = 0.015  # [m] a human fingertip this close to the object's surface touches it
GAP_FRAMES = 3  # contact gaps of up to this many frames inside a hold are filled
RAMP_FRAMES = 5  # the closure step ramps in and out over this many frames
RELEASE_FRAMES = 10  # after a hold the flexion joints are driven to the open hand over this many frames
CLOSE_FRAMES = 10  # the hand counts as closed this many frames (0.33 s at 30 fps) after a hold starts
THUMB_OPPOSITION = 0.0  # weight of the direction to the other fingertips in the thumb's closing direction
FLEXION_SHARE = 0.5  # a joint is a flexion joint when at least this share of its tip's motion is along its closing direction
CLEARANCE = True  # the palm clearance step (module docstring)
FOLLOW = True  # the object-following step (module docstring)
FOLLOW_RAMP = 10  # the object-following step blends in over this many frames after the grasp
FOLLOW_MAX = (0.05, 0.6)  # [m], [rad] the largest correction at the grasp the object-following step makes
FOLLOW_PASSES = 2  # the object-following step: the reading at the grasp, then this many - 1 corrections (refollow)


def is_composite(embodiment: Any) -> bool:
    """Whether ``embodiment`` is an arm + hand composite (its spec's kind, data the spec declares)."""
    return getattr(getattr(embodiment, "spec", None), "kind", None) == "arm+hand"


def is_hand(embodiment: Any) -> bool:
    """Whether ``embodiment`` is a dexterous hand (its spec's kind)."""
    return getattr(getattr(embodiment, "spec", None), "kind", None) == "hand"


def human_tip_contact(demo: Any, hand: Any, object_name: str) -> tuple[np.ndarray, tuple[str, ...]]:
    """(T, F) bool: the human fingertip of each of the hand's fingers within :data:`HOLD_CONTACT` of the surface of
    ``object_name``, and the F finger names (the spec's tip order).

    Raises:
        ValidationError: the demo has no track of the hand's side.
    """
    import trimesh

    from rwsdk.embodiments.hand.spec import FINGER_KEYPOINTS
    from rwsdk_mujoco.objects import _load_mesh

    track = next((h for h in demo.hands if h.side == hand.side), None)
    if track is None:
        raise ValidationError(
            f"MujocoSimulator.replay({hand.name}, demo).hands", f"a {hand.side} hand track", repr([h.side for h in demo.hands])
        )
    sd = hand.side_spec
    fingers = tuple(sd.points[i].finger for i in hand.tip_indices)
    kp = np.asarray(track.keypoints, float)[:, [FINGER_KEYPOINTS[f][-1] for f in fingers]]
    valid = np.asarray(track.complete, bool) & np.isfinite(kp).all(axis=(1, 2))
    obj = demo.object(object_name)
    valid &= np.asarray(obj.valid, bool)
    idx = np.flatnonzero(valid)
    dist = np.full(kp.shape[:2], np.inf)
    if idx.size:
        inv = np.linalg.inv(obj.poses[idx])  # the tips in the object's frame, against its mesh (trimesh)
        local = np.einsum("tij,tkj->tki", inv[:, :3, :3], kp[idx]) + inv[:, None, :3, 3]
        _, d, _ = trimesh.proximity.closest_point(_load_mesh(obj), local.reshape(-1, 3))
        dist[idx] = d.reshape(len(idx), -1)
    return dist < HOLD_CONTACT, fingers


def contact_hold(contact: np.ndarray, fingers: tuple[str, ...]) -> np.ndarray:
    """(T,) bool hold frames from the human's fingertip contact (T, F): the thumb and another finger touch, gaps of
    up to :data:`GAP_FRAMES` filled."""
    thumb = contact[:, fingers.index("thumb")]
    others = np.delete(contact, fingers.index("thumb"), axis=1).any(axis=1)
    hold = thumb & others
    on = np.flatnonzero(hold)
    for a, b in itertools.pairwise(on):
        if 1 < b - a <= GAP_FRAMES + 1:
            hold[a:b] = True
    return hold


def closure_directions(hand: Any) -> tuple[np.ndarray, np.ndarray]:
    """Per trajectory column of ``hand``: the finger it moves (index into the tip order, -1: none) and its closing
    direction (+1 / -1, 0 for a joint that is not a flexion joint); see the module docstring."""
    q0 = hand.rest_pose()
    n = np.asarray(hand.side_spec.wrist, float)[:3, 0]  # the palm normal (the side fingers flex to) in the palm frame
    tips = hand.tip_indices
    h = 1e-4
    base = hand.points(q0[None])[0, tips]
    moved = hand.points(q0[None] + h * np.eye(len(q0)))[:, tips]  # (n, F, 3)
    dp = (moved - base[None]) / h
    speed = np.linalg.norm(dp, axis=-1)  # (n, F) [m/rad]
    finger = np.where(speed.max(axis=1) > 1e-6, speed.argmax(axis=1), -1)
    names = [hand.side_spec.points[i].finger for i in tips]
    thumb = names.index("thumb")
    to_fingers = np.delete(base, thumb, axis=0).mean(axis=0) - base[thumb]
    closing = np.tile(n, (len(tips), 1))  # the fingers close towards the palm normal, the thumb towards the fingers too
    closing[thumb] = n + THUMB_OPPOSITION * to_fingers / np.linalg.norm(to_fingers)
    closing /= np.linalg.norm(closing, axis=1, keepdims=True)
    sign = np.zeros(len(q0))
    for c, f in enumerate(finger):
        if f < 0:
            continue
        along = float(dp[c, f] @ closing[f])
        if abs(along) >= FLEXION_SHARE * speed[c, f]:
            sign[c] = np.sign(along)
    return finger, sign


def closed(hold: np.ndarray) -> np.ndarray:
    """(T,) the hand's closure command for :func:`rwsdk_mujoco.episode.run_physics`: 1 from :data:`CLOSE_FRAMES` frames
    after the start of each hold run to its end, else 0. The grasp is established at the first frame the command is
    1 and the object is within reach; the fingers of a retargeted hand keep moving with the human's (0.3-0.6 rad/s
    on TACO), so the arms' "fingers have stopped" test does not apply."""
    g = np.zeros(len(hold))
    on = np.flatnonzero(np.diff(np.r_[0, hold.astype(int)]) == 1)
    for a in on:
        end = a + int(np.argmin(hold[a:])) if not hold[a:].all() else len(hold)
        g[min(a + CLOSE_FRAMES, end) : end] = 1.0
    return g


def dropped_from_plan(trace: Any, plan_tcp: np.ndarray, human: np.ndarray, hold: np.ndarray, drop_tol: float) -> int | None:
    """The first frame of a hold run, after its grasp was established, where the simulated object has moved more than
    ``drop_tol`` [m] further from where the plan holds it than it was at establishment; None if never.

    A retargeted hand re-grasps as the human's fingers do: on TACO the human's roller moves 2.5-4 cm in the frame
    of the planned grasp centre during the hold, so the arms' test (the object moving ``drop_tol`` relative to the
    TCP) would call a hand that follows the human's grasp exactly a drop. The plan is the human's object
    ``human`` (T, 4, 4) in the planned grasp-centre frame ``plan_tcp`` (T, 4, 4); the simulated one is
    ``trace.obj`` in ``trace.tcp``.
    """

    def rel(tcp: np.ndarray, obj: np.ndarray) -> np.ndarray:
        return np.einsum("tji,tj->ti", tcp[:, :3, :3], obj[:, :3, 3] - tcp[:, :3, 3])

    off = np.linalg.norm(rel(trace.tcp, trace.obj) - rel(plan_tcp, human), axis=1)
    starts = sorted(trace.grasp_frames)
    for a in starts:
        end = a + int(np.argmin(hold[a:])) if not hold[a:].all() else len(hold)
        late = np.flatnonzero(off[a:end] > off[a] + drop_tol)
        if late.size:
            return int(a + late[0])
    return None


def bounding_radius(geom: Any) -> float:
    """[m] the largest distance from the object's origin to a vertex of its convex pieces: a hand holds an object
    by any part (the TACO roller by its handle, 11-13 cm from the roller's origin), so "within reach" of the hand's
    grasp centre is inside the object's bounding sphere (plus ``Tolerances.grasp_extra``), not its half extent."""
    return float(max(np.linalg.norm(p, axis=1).max() for p in geom.pieces))


def _after(hold: np.ndarray, n: int) -> np.ndarray:
    """(T,) bool: the ``n`` frames after the end of each run of ``hold`` (T,)."""
    out = np.zeros(len(hold), bool)
    for b in np.flatnonzero(np.diff(np.r_[hold.astype(int), 0]) == -1):
        out[b + 1 : b + 1 + n] = True
    return out


def _ramp(mask: np.ndarray) -> np.ndarray:
    """(T,) in [0, 1]: ``mask`` (T,) bool smoothed by a centred moving average of :data:`RAMP_FRAMES` frames."""
    kernel = np.ones(RAMP_FRAMES) / RAMP_FRAMES
    return np.convolve(mask.astype(float), kernel, mode="same")


def squeezed(
    q: np.ndarray, contact: np.ndarray, hold: np.ndarray, finger: np.ndarray, sign: np.ndarray, amount: float,
    lower: np.ndarray, upper: np.ndarray, opened: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Hand columns ``q`` (T, n) with the grasp-closure step: each flexion column of a finger in contact on a hold
    frame aimed up to ``amount`` [rad] further along ``sign``, clipped into [``lower``, ``upper``]. Returns the new
    columns and the (T, n) extra closure the step added [rad] (the release after a hold, to the open hand
    ``opened`` (n,), is not in it)."""
    extra = np.zeros_like(q)
    release = _after(hold, RELEASE_FRAMES)
    for f in range(contact.shape[1]):
        cols = np.flatnonzero((finger == f) & (sign != 0))
        if cols.size:
            extra[:, cols] = _ramp(contact[:, f] & hold)[:, None] * amount * sign[cols][None]
    out = np.clip(q + extra, lower, upper)
    added = out - np.clip(q, lower, upper)
    if opened is not None:  # the release: flexion joints driven to the open hand
        flex = np.flatnonzero(sign != 0)
        r = _ramp(release & ~hold)[:, None]
        out[:, flex] = (1 - r) * out[:, flex] + r * np.clip(opened[flex], lower[flex], upper[flex])[None]
    return out, added


def wrist_columns(palm: np.ndarray, ref: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The floating wrist's reference pose (4, 4) and its six columns (T, 6): translation of the palm in the
    reference's axes [m], then the intrinsic x-y-z Euler angles of the palm rotation relative to it [rad], unwrapped.
    ``ref`` (4, 4): a given reference (a scene already built); default the mean palm rotation at the first palm position.

    Raises:
        ValidationError: the palm turns within 0.1 rad of the Euler angles' gimbal lock (> ~84 deg from its mean).
    """
    from scipy.spatial.transform import Rotation

    if ref is None:
        ref = np.eye(4)
        ref[:3, :3], ref[:3, 3] = Rotation.from_matrix(palm[:, :3, :3]).mean().as_matrix(), palm[0, :3, 3]
    rel = Rotation.from_matrix(ref[:3, :3].T @ palm[:, :3, :3])
    euler = np.unwrap(rel.as_euler("XYZ"), axis=0)
    if np.abs(euler[:, 1]).max() > np.pi / 2 - 0.1:
        raise ValidationError(
            "MujocoSimulator.replay(hand trajectory).ee_poses",
            "palm rotations within ~84 deg of their mean (the floating wrist's Euler angles)",
            f"{np.degrees(np.abs(euler[:, 1]).max()):.0f} deg",
        )
    trans = (palm[:, :3, 3] - ref[:3, 3]) @ ref[:3, :3]
    return ref, np.hstack([trans, euler])


def follow_weights(hold: np.ndarray, start: int) -> np.ndarray:
    """(T,) in [0, 1]: 0 before frame ``start``, rising linearly to 1 over :data:`FOLLOW_RAMP` frames, 1 to the end of
    the run of ``hold`` (T,) bool that ``start`` is in, 0 after it."""
    T = len(hold)
    end = start + int(np.argmin(hold[start:])) if not hold[start:].all() else T  # first frame after the run
    w = np.zeros(T)
    k = np.arange(T)
    w[start:end] = np.minimum(1.0, (k[start:end] - start + 1) / FOLLOW_RAMP)
    return w


def object_following(
    plan_tcp: np.ndarray, sim_obj: np.ndarray, human: np.ndarray, hold: np.ndarray, grasps: list[int]
) -> tuple[np.ndarray, np.ndarray]:
    """The grasp-centre targets (T, 4, 4) that carry the object where the human's went, and their weights (T,).

    For each grasp established at frame ``a`` (of a first replay of the plan ``plan_tcp`` (T, 4, 4)): the object
    as it then sits relative to the commanded grasp centre, ``rel = plan_tcp[a]^-1 sim_obj[a]``, gives the grasp
    centre that puts it at the human's pose, ``human[k] rel^-1`` (human: (T, 4, 4) per trajectory frame); the
    targets blend from the plan to it by :func:`follow_weights` (position linearly, rotation along the geodesic).
    """
    from scipy.spatial.transform import Rotation

    out, weight = plan_tcp.copy(), np.zeros(len(plan_tcp))
    from rwsdk.conventions import rotation_angle

    for a in grasps:
        w = follow_weights(hold, a)
        rel = np.linalg.solve(plan_tcp[a], sim_obj[a])
        goal = human @ np.linalg.inv(rel)
        shift = np.linalg.solve(plan_tcp[a], goal[a])
        if np.linalg.norm(shift[:3, 3]) > FOLLOW_MAX[0] or rotation_angle(shift[:3, :3]) > FOLLOW_MAX[1]:
            continue  # the grasp caught the object far from the human's: carrying it there is not a correction
        on = np.flatnonzero(w > 0)
        turn = Rotation.from_matrix(np.einsum("tji,tjk->tik", plan_tcp[on, :3, :3], goal[on, :3, :3])).as_rotvec()
        out[on, :3, :3] = plan_tcp[on, :3, :3] @ Rotation.from_rotvec(w[on, None] * turn).as_matrix()
        out[on, :3, 3] = plan_tcp[on, :3, 3] + w[on, None] * (goal[on, :3, 3] - plan_tcp[on, :3, 3])
        end = int(on[-1]) + 1  # after the hold: the retargeted withdrawal, moved as the release pose was
        after = np.arange(end, len(plan_tcp) if a == grasps[-1] else grasps[grasps.index(a) + 1])
        out[after] = (out[end - 1] @ np.linalg.inv(plan_tcp[end - 1]))[None] @ plan_tcp[after]
        w[after] = 1.0
        weight = np.maximum(weight, w)
    return out, weight


def refollow(goal: np.ndarray, sim_obj: np.ndarray, human: np.ndarray, hold: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """The grasp-centre targets ``goal`` (T, 4, 4) of a followed replay corrected by how the object sat in it.

    On each followed hold frame k (``weight`` > 0 and ``hold``, (T,)) the object's pose in the commanded grasp
    centre, ``rel_k = goal[k]^-1 sim_obj[k]`` (the replay's ``sim_obj``, (T, 4, 4)), gives the target that puts it
    at the human's ``human[k] rel_k^-1``; the correction (in the grasp-centre frame, smoothed over
    :data:`RAMP_FRAMES` frames, scaled by ``weight``) is applied, frames after a hold moved as its last frame.
    The object turns in a force-limited grasp as the hand carries it (Shadow: 0.3-0.4 rad on TACO), so the one
    reading at the grasp (:func:`object_following`) misses what the fingers let it do later."""
    from scipy.spatial.transform import Rotation

    out = goal.copy()
    on = np.flatnonzero((weight > 0) & hold)
    if not on.size:
        return out
    rel = np.linalg.solve(goal[on], sim_obj[on])
    delta = np.linalg.solve(goal[on], human[on] @ np.linalg.inv(rel))  # new target in the old target's frame
    kernel = np.ones(RAMP_FRAMES) / RAMP_FRAMES
    smooth = lambda x: np.stack([np.convolve(np.pad(c, RAMP_FRAMES // 2, mode="edge"), kernel, "valid") for c in x.T], 1)  # noqa: E731
    shift = smooth(delta[:, :3, 3]) * weight[on, None]
    turn = smooth(Rotation.from_matrix(delta[:, :3, :3]).as_rotvec()) * weight[on, None]
    step = np.tile(np.eye(4), (len(on), 1, 1))
    step[:, :3, :3], step[:, :3, 3] = Rotation.from_rotvec(turn).as_matrix(), shift
    out[on] = goal[on] @ step
    for b in np.flatnonzero(np.diff(np.r_[hold.astype(int), 0]) == -1):  # after each hold: moved as its last frame
        nxt = np.flatnonzero(np.diff(np.r_[0, hold.astype(int)])[b + 1 :] == 1)
        after = np.arange(b + 1, b + 1 + int(nxt[0]) if nxt.size else len(goal))
        out[after] = (out[b] @ np.linalg.inv(goal[b]))[None] @ goal[after]
    return out


def palm_clearance(scene: Any, q_run: np.ndarray, human: np.ndarray, valid: np.ndarray, iterations: int = 8) -> np.ndarray:
    """(T, 3) [m] world translation per frame that takes the palm (the bodies welded to it) out of the object placed
    at the human's pose ``human`` (T, 4, 4) relative to the planned hand ``q_run`` (T, n; floating wrist columns
    first): along the mean contact normal by the deepest penetration, repeated ``iterations`` times; 0 where the
    palm does not touch it or ``valid`` (T,) is False. Smoothed over :data:`RAMP_FRAMES` frames."""
    import mujoco

    from rwsdk.conventions import matrix_to_quat_wxyz
    from rwsdk_mujoco.episode import set_joint_positions

    m, d = scene.model, mujoco.MjData(scene.model)
    work = dataclasses.replace(scene, data=d)
    body, adr, _ = scene.objects[scene.target]
    palm = int(m.body_weldid[scene.ee_body])
    group = m.body_weldid[m.geom_bodyid] == palm
    on_obj = m.geom_bodyid == body
    mujoco.mj_kinematics(m, d)
    ref = d.xmat[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "wrist_ref")].reshape(3, 3).copy()  # the slides' axes
    out = np.zeros((len(q_run), 3))
    for k in np.flatnonzero(valid):
        row = q_run[k].copy()
        for _ in range(iterations):
            set_joint_positions(work, row)
            d.qpos[adr : adr + 3], d.qpos[adr + 3 : adr + 7] = human[k, :3, 3], matrix_to_quat_wxyz(human[k, :3, :3])
            mujoco.mj_forward(m, d)
            depth, normal = 0.0, np.zeros(3)
            for i in range(d.ncon):
                c = d.contact[i]
                g1, g2 = c.geom1, c.geom2
                if (group[g1] and on_obj[g2]) or (group[g2] and on_obj[g1]):
                    n = np.asarray(c.frame[:3]) * (1.0 if on_obj[g1] else -1.0)  # from the object to the palm
                    depth, normal = max(depth, -float(c.dist)), normal + max(-float(c.dist), 0.0) * n
            if depth < 1e-3 or not normal.any():
                break
            v = normal / np.linalg.norm(normal) * (depth + 1e-3)
            row[:3] += ref.T @ v
            out[k] += v
    kernel = np.ones(RAMP_FRAMES) / RAMP_FRAMES
    return np.stack([np.convolve(out[:, i], kernel, mode="same") for i in range(3)], axis=1)


def _moved(palm: np.ndarray, clear: np.ndarray) -> np.ndarray:
    out = palm.copy()
    out[:, :3, 3] += clear
    return out


def palm_poses(embodiment: Any, trajectory: Any) -> np.ndarray:
    """(T, 4, 4) the palm poses in A the trajectory asks for (a composite's: its TCP poses moved to the palm).

    Raises:
        ValidationError: the trajectory has no ``ee_poses``.
    """
    if trajectory.ee_poses is None:
        raise ValidationError(f"MujocoSimulator.replay({embodiment.name}, trajectory)", "ee_poses (palm / TCP poses)", "none")
    ee = np.asarray(trajectory.ee_poses, float)
    if is_composite(embodiment):
        return ee @ np.linalg.inv(embodiment.arm.spec.tcp) @ np.asarray(embodiment.mount)
    return ee


def _arm_model(embodiment: Any, trajectory: Any) -> Any:
    """The composite's arm RobotModel placed where the trajectory's TCP poses put it (as its posed model does)."""
    arm = embodiment.arm
    dof = arm.model.nq
    q0, tcp0 = np.asarray(trajectory.q, float)[0, :dof], np.asarray(trajectory.ee_poses, float)[0]
    base = tcp0 @ np.linalg.inv(arm.model.fk(q0)) @ np.asarray(arm.model.base_pose)
    return arm.model if np.allclose(base, arm.model.base_pose, atol=1e-9) else arm.model.with_base(base)


def _arm_resolve(composite: Any, trajectory: Any, target: np.ndarray, moved: np.ndarray) -> np.ndarray:
    """(T, dof) the composite's arm joints for its palm poses ``target`` (T, 4, 4) on the frames ``moved`` (T,) bool
    (the palm clearance), each run of them solved warm-started from the trajectory's joints at the frame before it
    (:func:`_arm_follow`); the other frames keep the trajectory's joints. A re-anchored solve (the arm's own
    retarget) picked another IK branch on TACO: a 6.4 rad joint step at frames 15/16 and 120, the hand 1.14 m off
    its plan; warm-started the steps stay <= 0.13 rad/frame."""
    dof = composite.arm.model.nq
    q = np.asarray(trajectory.q, float)[:, :dof].copy()
    edges = np.diff(np.r_[0, moved.astype(int), 0])
    for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True):
        run = np.zeros(len(q), bool)
        run[a:b] = True
        q = _arm_follow(composite, trajectory, q, target, run)
    return q


def _arm_palms(composite: Any, trajectory: Any, q_arm: np.ndarray) -> np.ndarray:
    """(T, 4, 4) the palm poses in A of the composite's arm joints ``q_arm`` (T, dof) (the placed arm's FK)."""
    model = _arm_model(composite, trajectory)
    tcp = np.stack([model.fk(q) for q in q_arm])
    return tcp @ np.linalg.inv(composite.arm.spec.tcp) @ np.asarray(composite.mount)


def _arm_follow(composite: Any, trajectory: Any, q_arm: np.ndarray, target: np.ndarray, on: np.ndarray) -> np.ndarray:
    """(T, dof) the arm joints ``q_arm`` (T, dof) with the frames ``on`` (T,) bool (one run) re-solved for the palm
    poses ``target`` (T, 4, 4), warm-started from the frame before them (frame 0's own joints for a run from frame 0):
    the IK branch stays the one the replay is on (a re-anchored solve, the arm's own retarget, may pick another when
    the targets near its anchor move: ur5e jumped 4.8 rad)."""
    from rwsdk.ik.solve import solve_sequence

    arm = composite.arm
    idx = np.flatnonzero(on)
    a, b = int(idx[0]), int(idx[-1]) + 1
    tcp = target[a:b] @ np.linalg.inv(np.asarray(composite.mount)) @ arm.spec.tcp
    dt = float(np.median(np.diff(np.asarray(trajectory.timestamps, float))))
    res = solve_sequence(_arm_model(composite, trajectory), tcp, q_init=q_arm[max(a - 1, 0)], options=arm.ik_options(dt))
    out = q_arm.copy()
    out[a:b] = np.asarray(res.q, float)[:, : q_arm.shape[1]]
    return out


def _following_info(weight: np.ndarray, goal: np.ndarray | None, plan: np.ndarray) -> dict[str, Any]:
    """The report's record of the object-following step: the frames it acted on and how far it moved the grasp
    centre from the retargeted one (position [m], rotation [rad])."""
    from rwsdk.conventions import rotation_angle

    on = np.flatnonzero(weight > 0)
    if goal is None or not on.size:
        return {"frames": 0, "shift_max_m": 0.0, "turn_max_rad": 0.0}
    d = np.linalg.solve(plan[on], goal[on])
    return {
        "frames": int(on.size), "start": int(on[0]), "shift_max_m": float(np.linalg.norm(d[:, :3, 3], axis=1).max()),
        "turn_max_rad": float(max(rotation_angle(r) for r in d[:, :3, :3])),
    }  # fmt: skip


def replay_hand(
    sim: Any, embodiment: Any, trajectory: Any, demo: Any, mode: str, on_frame: Any, target: str | None, tol: Any
) -> ReplayReport:
    """Physics (or weld) replay of a hand or arm + hand ``trajectory`` with ``demo``'s objects; see the module doc.

    ``sim``: the :class:`rwsdk_mujoco.simulator.MujocoSimulator` (its scene cache and report).

    Raises:
        ValidationError: no demo object, a trajectory of other columns, no palm poses, no human hand track.
    """
    import mujoco

    from rwsdk_mujoco.clock import source_frames
    from rwsdk_mujoco.episode import run_physics
    from rwsdk_mujoco.follow import follow_checks
    from rwsdk_mujoco.hand_scene import build_arm_hand, build_floating_hand, grasp_centre
    from rwsdk_mujoco.objects import object_geometry
    from rwsdk_mujoco.simulator import _geometry_key, _hold_mask, scene_objects

    composite = is_composite(embodiment)
    hand = embodiment.hand if composite else embodiment
    where = f"MujocoSimulator.replay({embodiment.name}, mode={mode!r})"
    if demo is None or not demo.objects:
        raise ValidationError(where, "a canonical demo with an object", repr(demo))
    names = tuple(trajectory.joint_names)
    want = tuple(embodiment.joint_names) if composite else tuple(hand.kinematics.names)
    if names != want:
        raise ValidationError(where, f"{embodiment.name} columns {list(want)}", repr(list(names)))
    palm = palm_poses(embodiment, trajectory)
    q = np.asarray(trajectory.q, float)
    t = np.asarray(trajectory.timestamps, float)
    geoms, table_z = scene_objects(demo, target)
    obj = demo.object(geoms[0][0].name)
    played = source_frames(trajectory, demo)
    contact, fingers = human_tip_contact(demo, hand, obj.name)
    contact = contact[played]
    hold, demo_holds = _hold_mask(demo, obj.name, np.zeros(len(t)), played)
    source = "demo hold segments"
    if not demo_holds:
        hold, demo_holds, source = contact_hold(contact, fingers), True, "human fingertip contact"
    # the hand's columns with the grasp-closure step
    dof = len(names) - len(hand.kinematics.names)
    finger, sign = closure_directions(hand)
    lo, hi = hand.joint_limits()
    amount = float(hand.spec.sim.squeeze)
    q_hand, extra = squeezed(q[:, dof:], contact, hold, finger, sign, amount, lo, hi, hand.rest_pose())
    key_objs = (tuple((_geometry_key(g), p.tobytes(), f) for g, p, f in geoms), tuple(hand.spec.sim.to_dict().values()))
    if composite:
        arm_model = _arm_model(embodiment, trajectory)
        key = ("arm+hand", embodiment.name, key_objs, round(table_z, 6), np.asarray(arm_model.base_pose).tobytes())
        if key not in sim._models:
            sim._models[key] = build_arm_hand(embodiment, arm_model, geoms, table_z)
        q_run = np.hstack([q[:, :dof], q_hand])
    else:
        ref, wrist = wrist_columns(palm)
        key = ("hand", embodiment.name, key_objs, round(table_z, 6), ref.tobytes())
        if key not in sim._models:
            sim._models[key] = build_floating_hand(hand, ref, geoms, table_z)
        q_run = np.hstack([wrist, q_hand])
    sc = sim._models[key]
    sc.data = mujoco.MjData(sc.model)
    sim._scene = sc
    clear = np.zeros((len(t), 3))
    if CLEARANCE:
        near = (_ramp(hold) > 0) & np.asarray(obj.valid, bool)[played]
        if composite:  # measured on the floating hand at the same palm poses; the arm then re-solves its IK
            ref, wrist = wrist_columns(palm)
            fkey = ("hand", hand.name, key_objs, round(table_z, 6), ref.tobytes())
            if fkey not in sim._models:
                sim._models[fkey] = build_floating_hand(hand, ref, geoms, table_z)
            free = sim._models[fkey]
            clear = palm_clearance(free, np.hstack([wrist, q_hand]), obj.poses[played], near)
            q_run[:, :dof] = _arm_resolve(embodiment, trajectory, _moved(palm, clear), np.linalg.norm(clear, axis=1) > 0)
        else:
            mujoco.mj_kinematics(sc.model, sc.data)
            ref_R = sc.data.xmat[mujoco.mj_name2id(sc.model, mujoco.mjtObj.mjOBJ_BODY, "wrist_ref")].reshape(3, 3)
            clear = palm_clearance(sc, q_run, obj.poses[played], near)
            q_run[:, :3] += clear @ ref_R  # world offsets in the reference axes of the slides
    reach = bounding_radius(object_geometry(obj))
    g = closed(hold)
    sc.finger_dofs = ()  # established by the clock (closed()), not by finger speed: retargeted fingers keep moving
    follow_w = np.zeros(len(t))
    if FOLLOW and mode != "weld":
        first = run_physics(sc, q_run, t, hold, g, False, tol, reach, None)  # the plan as it is: where the grasp sits
        goal, follow_w = None, np.zeros(len(t))
        if first.grasp_frames:
            asked = _arm_palms(embodiment, trajectory, q_run[:, :dof]) if composite else _moved(palm, clear)
            plan = asked @ grasp_centre(hand)  # the grasp centre the servos were asked for (the arm: its FK)
            goal, follow_w = object_following(plan, first.obj, obj.poses[played], hold, first.grasp_frames)
            palm_goal = goal @ np.linalg.inv(grasp_centre(hand))
            for p in range(FOLLOW_PASSES if follow_w.any() else 0):
                if p:  # a followed replay, not judged: how the object sat in the grasp then corrects the targets
                    sc.data = mujoco.MjData(sc.model)
                    again = run_physics(sc, q_run, t, hold, g, False, tol, reach, None)
                    if not again.grasp_frames:
                        break
                    goal = refollow(goal, again.obj, obj.poses[played], hold, follow_w)
                    palm_goal = goal @ np.linalg.inv(grasp_centre(hand))
                if composite:
                    q_run[:, :dof] = _arm_follow(embodiment, trajectory, q_run[:, :dof], palm_goal, follow_w > 0)
                else:
                    q_run[:, :6] = wrist_columns(palm_goal, ref)[1]
        sc.data = mujoco.MjData(sc.model)
    tr = run_physics(sc, q_run, t, hold, g, mode == "weld", tol, reach, on_frame)
    ref_tcp = _moved(palm, clear) @ grasp_centre(hand) if not follow_w.any() else goal  # what the wrist was asked
    tr.dropped_at = dropped_from_plan(tr, ref_tcp, obj.poses[played], hold, tol.drop_tol)
    ee = np.linalg.norm(tr.tcp[:, :3, 3] - ref_tcp[:, :3, 3], axis=1)
    follow = follow_checks(tr.obj, obj.poses, played, hold, tol.pos_tol, tol.hold_rot_tol, tol.lift_ratio)
    ik_none = trajectory.converged is not None and not np.asarray(trajectory.converged, bool).any()
    held = demo_holds and bool(hold.any())
    rep = sim._report(
        embodiment.name, mode, tr, ee, obj, held, tol, len(t), float(t[-1] - t[0]), tracked="grasp centre", follow=follow,
        ik_none=ik_none,
    )  # fmt: skip
    set_down = rep.reason if rep.reason.startswith("final object pose") else ""
    if set_down:  # judged by the holds (module docstring): the set-down after the release is reported, not judged
        rep = dataclasses.replace(rep, success=True, failure_frame=None, reason="")
    from rwsdk_mujoco.episode import bystanders

    others, omitted = bystanders(sc, tr, demo)
    squeezed_frames = {
        f: int((np.abs(extra[:, (finger == i) & (sign != 0)]) > 1e-9).any(axis=1).sum()) for i, f in enumerate(fingers)
    }
    info = {
        "wrist": "arm" if composite else "floating 6-DoF (force-limited servos)",
        "hold_source": source,
        "hold_frames": int(hold.sum()),
        "set_down": set_down or "final object pose within tolerance",
        "palm_clearance_max_m": float(np.linalg.norm(clear, axis=1).max()),
        "squeeze_rad": amount,
        "squeeze_max_rad": float(np.abs(extra).max(initial=0.0)),
        "object_following": _following_info(follow_w, goal, _moved(palm, clear) @ grasp_centre(hand)),
        "squeezed_frames": squeezed_frames,
        "finger_kp": float(hand.spec.sim.finger_kp),
        "finger_force": float(hand.spec.sim.finger_force),
        "base_force": None if composite else float(hand.spec.sim.base_force),
        "base_torque": None if composite else float(hand.spec.sim.base_torque),
    }
    return dataclasses.replace(
        rep, object=sc.target, other_objects=others, omitted_objects=omitted, gripper_model="model file", hand=info
    )
