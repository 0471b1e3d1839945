"""Embodiment kinematics checks: the model file loads in Pinocchio (and MuJoCo) and agrees with the plugin's model,
joint order; and, written once over the kinematics protocol (:mod:`rwsdk.conformance.frames`, a RobotModel's TCP or
a hand's / humanoid's frames alike), limits, deterministic FK and Jacobians that match finite differences."""

from __future__ import annotations

from typing import Any

import numpy as np

from rwsdk.conformance import checks_embodiment_frames as frames
from rwsdk.conformance.context import Context
from rwsdk.conformance.fixtures import random_configurations
from rwsdk.conformance.registry import CheckFailed, CheckSkipped, check
from rwsdk.conventions import pose_errors

FK_TOL = 1e-9  # [m] plugin FK vs an independent load of the same file with Pinocchio
MJ_TOL = 1e-6  # [m, rad] Pinocchio vs MuJoCo FK (MuJoCo composes quaternions in float64 too)
JAC_TOL = 1e-5  # [m/rad, rad/rad] Jacobian vs central differences, eps = 1e-6


def _file_model(m: Any) -> Any:
    import pinocchio as pin

    if m.source_format == "mjcf":
        return pin.buildModelFromMJCF(m.source_path)
    if m.urdf_xml is not None:
        return pin.buildModelFromXML(m.urdf_xml)
    return pin.buildModelFromUrdf(m.source_path)


def _full_q(full: Any, m: Any, q: np.ndarray) -> np.ndarray:
    """Pinocchio q of the file's full model: controlled and locked joints at their values, continuous
    joints (nq 2) as (cos, sin) of their angle, every other joint neutral."""
    import pinocchio as pin

    qf = np.array(pin.neutral(full))
    values = {**m.locked_values, **dict(zip(m.joint_names, q))}
    for name, v in values.items():
        if full.existJointName(name):
            j = full.joints[full.getJointId(name)]
            qf[j.idx_q : j.idx_q + j.nq] = (np.cos(v), np.sin(v)) if j.nq == 2 else v
    return qf


def _one_coordinate(full: Any, name: str, continuous: bool) -> bool:
    """The joint exists and has one coordinate: nq 1, or nq 2 / nv 1 for a continuous joint."""
    if not full.existJointName(name):
        return False
    j = full.joints[full.getJointId(name)]
    return j.nv == 1 and j.nq == (2 if continuous else 1)


def _continuous(m: Any) -> np.ndarray:
    """(n,) bool: the continuous (unbounded revolute) joints of a model or frame kinematics; none when it does not say."""
    c = getattr(m, "continuous", None)
    return np.zeros(len(m.joint_names), bool) if c is None else np.asarray(c, bool)


@check("embodiment.pinocchio_model", "embodiment", requires=("kinematics", "model_file"))
def pinocchio_model(ctx: Context) -> tuple[str, dict]:
    """The model file loads in Pinocchio on its own; every controlled joint is a 1-DoF joint of it; FK agrees."""
    import pinocchio as pin

    m = ctx.model()
    full = _file_model(m)
    continuous = _continuous(m)
    missing = [j for j, c in zip(m.joint_names, continuous) if not _one_coordinate(full, j, bool(c))]
    if missing:
        raise CheckFailed(f"joints {missing} are not 1-DoF (or continuous, as the model says) joints of {m.source_path}")
    if not full.existFrame(m.ee_frame):
        raise CheckFailed(f"ee frame {m.ee_frame!r} is not a frame of {m.source_path}")
    data, fid = full.createData(), full.getFrameId(m.ee_frame)
    worst = 0.0
    for q in random_configurations(m, ctx.rng(1), 10, collision_free=False):
        pin.framesForwardKinematics(full, data, _full_q(full, m, q))
        ref = m.base_pose @ data.oMf[fid].homogeneous @ m.tcp_offset
        worst = max(worst, *map(float, pose_errors(ref, m.fk(q))))
    if worst > FK_TOL:
        raise CheckFailed(f"plugin FK differs from Pinocchio on {m.source_path} by {worst:.3g} (tol {FK_TOL:g})", max_err=worst)
    return f"{full.njoints - 1} joints in file, {m.nq} controlled, FK max err {worst:.2g}", {"max_err": worst}


@check("embodiment.joint_order", "embodiment", requires=("kinematics", "model_file"))
def joint_order(ctx: Context) -> str:
    """Declared joints (info()['joints']) = model joints, in the model file's own order (root to tip)."""
    m = ctx.model()
    declared = list(ctx.plugin.info().get("joints", []))
    if declared != list(m.joint_names):
        raise CheckFailed(f"info()['joints'] {declared} != model joint order {list(m.joint_names)}")
    full = _file_model(m)
    ids = [full.getJointId(j) for j in m.joint_names if full.existJointName(j)]
    if ids != sorted(ids):
        file_order = sorted(m.joint_names, key=lambda j: full.getJointId(j) if full.existJointName(j) else 10**6)
        raise CheckFailed(f"joint order {list(m.joint_names)} is not the model file's order {file_order}")
    cols = list(getattr(ctx.plugin, "joint_names", m.joint_names))
    if cols[: m.nq] != list(m.joint_names):
        raise CheckFailed(f"trajectory columns {cols} do not start with the model joints {list(m.joint_names)}")
    return f"{m.nq} joints in file order"


@check("embodiment.mujoco_agreement", "embodiment", requires=("kinematics", "model_file", "mujoco"))
def mujoco_agreement(ctx: Context) -> tuple[str, dict]:
    """The MJCF compiles in MuJoCo; the joints exist there in the same order; MuJoCo FK = plugin FK."""
    try:
        import mujoco
    except ImportError as exc:
        raise CheckSkipped("mujoco is not installed: pip install 'rwsdk[robotics]'") from exc
    m = ctx.model()
    mj = mujoco.MjModel.from_xml_path(m.source_path)
    jid = {j: mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, j) for j in m.joint_names}
    missing = [j for j, i in jid.items() if i < 0]
    if missing:
        raise CheckFailed(f"joints {missing} are not in the MuJoCo model of {m.source_path}")
    if list(jid.values()) != sorted(jid.values()):
        raise CheckFailed(f"joint order {list(m.joint_names)} differs from MuJoCo's {sorted(jid, key=jid.get)}")
    body = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, m.ee_frame)
    site = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_SITE, m.ee_frame)
    if body < 0 and site < 0:
        raise CheckFailed(f"ee frame {m.ee_frame!r} is neither a body nor a site of the MuJoCo model")
    d = mujoco.MjData(mj)
    worst = 0.0
    for q in random_configurations(m, ctx.rng(2), 10, collision_free=False):
        d.qpos[:] = mj.qpos0
        for name, v in {**m.locked_values, **dict(zip(m.joint_names, q))}.items():
            i = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, name)
            if i >= 0:
                d.qpos[mj.jnt_qposadr[i]] = v
        mujoco.mj_kinematics(mj, d)
        T = np.eye(4)
        T[:3, :3] = (d.xmat[body] if body >= 0 else d.site_xmat[site]).reshape(3, 3)
        T[:3, 3] = d.xpos[body] if body >= 0 else d.site_xpos[site]
        worst = max(worst, *map(float, pose_errors(m.base_pose @ T @ m.tcp_offset, m.fk(q))))
    if worst > MJ_TOL:
        raise CheckFailed(f"MuJoCo FK differs from the plugin's by {worst:.3g} (tol {MJ_TOL:g})", max_err=worst)
    return f"MuJoCo {mujoco.__version__}: {mj.njnt} joints, FK max err {worst:.2g}", {"max_err": worst}


def _configs(fk: Any, rng: np.random.Generator, n: int, margin: float = 0.05) -> np.ndarray:
    """(n, n_joints) uniform inside the limits shrunk by ``margin`` (continuous joints: one turn); no collision test."""
    return random_configurations(fk, rng, n, margin=margin, collision_free=False)


@check("embodiment.neutral_within_limits", "embodiment", requires=("kinematics|frame_kinematics",))
def neutral_within_limits(ctx: Context) -> str:
    """lower < upper, finite (continuous joints: exactly -inf / +inf); neutral and home pose within the limits; the
    trajectory columns start with the kinematic joints."""
    fk = ctx.frames()
    lo, hi = np.asarray(fk.lower, float), np.asarray(fk.upper, float)
    cont = _continuous(fk)
    finite = np.isfinite(lo) & np.isfinite(hi) & (lo < hi)
    bad = [fk.joint_names[i] for i in np.flatnonzero(~finite & ~cont)]
    if bad:
        raise CheckFailed(f"joints {bad} have no finite range lower < upper")
    fake = [fk.joint_names[i] for i in np.flatnonzero(cont & ~(np.isneginf(lo) & np.isposinf(hi)))]
    if fake:
        raise CheckFailed(f"continuous joints {fake} have limits: a joint without end stops must report -inf / +inf")
    problems = frames.posture_problems(ctx.plugin, fk.joint_names, fk.neutral(), lo, hi, "the kinematics'")
    cols = list(getattr(ctx.plugin, "joint_names", fk.joint_names))
    if cols[: len(fk.joint_names)] != list(fk.joint_names):
        problems.append(f"trajectory columns {cols} do not start with the kinematic joints {list(fk.joint_names)}")
    if problems:
        raise CheckFailed("; ".join(problems))
    return f"{len(lo)} joints ({int(cont.sum())} continuous), {len(fk.frame_names)} frames, neutral and home inside limits"


@check("embodiment.fk_deterministic", "embodiment", requires=("kinematics|frame_kinematics",))
def fk_deterministic(ctx: Context) -> str:
    """Frame positions (and rotations) are bit-identical when repeated (interleaved with other q), finite, depend on
    q; rotations are proper; a RobotModel's fk_batch = fk."""
    fk = ctx.frames()
    oriented = bool(getattr(fk, "oriented", False))
    Q = _configs(fk, ctx.rng(3), 10)
    F = len(fk.frame_names)

    def evaluate(order: np.ndarray) -> np.ndarray:
        out = []
        for q in Q[order]:
            p = np.asarray(fk.frame_positions(q), float)
            if p.shape != (F, 3):
                raise CheckFailed(f"frame_positions returns shape {p.shape}, expected ({F}, 3)")
            if oriented:
                p = np.concatenate([p, np.asarray(fk.frame_rotations(q), float).reshape(F, 9)], axis=1)
            out.append(p)
        return np.stack(out)

    first = evaluate(np.arange(10))
    again = evaluate(np.arange(10)[::-1])[::-1]
    if not np.isfinite(first).all():
        raise CheckFailed("frame_positions returns NaN or inf for in-limit q")
    if not np.array_equal(first, again):
        raise CheckFailed(f"frame kinematics changed between calls by up to {np.abs(first - again).max():.3g}")
    if float(np.ptp(first[:, :, :3], axis=0).max()) == 0.0:
        raise CheckFailed("frame_positions does not depend on q")
    if oriented:
        R = first[:, :, 3:].reshape(-1, 3, 3)
        ortho = np.abs(R @ np.swapaxes(R, 1, 2) - np.eye(3)).max()
        if ortho > 1e-9 or np.abs(np.linalg.det(R) - 1).max() > 1e-9:
            raise CheckFailed(f"frame_rotations are not proper rotations (orthonormality error {ortho:.3g})")
    if "kinematics" in ctx.declaration.capabilities:  # the RobotModel's own batch API agrees with its fk
        m = ctx.model()
        single = np.stack([m.fk(q) for q in Q])
        batch = m.fk_batch(Q)
        if not np.allclose(batch, single, atol=1e-12, rtol=0):
            raise CheckFailed(f"fk_batch differs from fk by {np.abs(batch - single).max():.3g}")
        if not np.array_equal(single[:, 3], np.tile([0, 0, 0, 1.0], (10, 1))):
            raise CheckFailed("fk returns improper poses (last row is not [0, 0, 0, 1])")
    return f"10 configurations x {F} frames{' (oriented)' if oriented else ''}, repeated calls bit-identical"


@check("embodiment.jacobian_fd", "embodiment", requires=("kinematics|frame_kinematics",))
def jacobian_fd(ctx: Context) -> tuple[str, dict]:
    """frame_jacobians (F, 3, n) (and, oriented, frame_angular_jacobians, world axes) = central differences of the
    frame positions (rotations perturbed on SO(3))."""
    from scipy.spatial.transform import Rotation

    fk, eps = ctx.frames(), 1e-6
    oriented = bool(getattr(fk, "oriented", False))
    n, F = len(fk.joint_names), len(fk.frame_names)
    worst = 0.0
    for q in _configs(fk, ctx.rng(4), 10, margin=0.01):
        J = np.asarray(fk.frame_jacobians(q), float)
        if J.shape != (F, 3, n):
            raise CheckFailed(f"frame_jacobians has shape {J.shape}, expected ({F}, 3, {n})")
        Ja = np.asarray(fk.frame_angular_jacobians(q), float) if oriented else None
        if Ja is not None and Ja.shape != (F, 3, n):
            raise CheckFailed(f"frame_angular_jacobians has shape {Ja.shape}, expected ({F}, 3, {n})")
        for i in range(n):
            dq = np.zeros(n)
            dq[i] = eps
            fd = (np.asarray(fk.frame_positions(q + dq)) - np.asarray(fk.frame_positions(q - dq))) / (2 * eps)
            worst = max(worst, float(np.abs(J[:, :, i] - fd).max()))
            if Ja is not None:
                Rp, Rm = np.asarray(fk.frame_rotations(q + dq)), np.asarray(fk.frame_rotations(q - dq))
                fd_a = Rotation.from_matrix(Rp @ np.swapaxes(Rm, 1, 2)).as_rotvec() / (2 * eps)
                worst = max(worst, float(np.abs(Ja[:, :, i] - fd_a).max()))
    if worst > JAC_TOL:
        raise CheckFailed(f"frame Jacobians differ from finite differences by {worst:.3g} (tol {JAC_TOL:g})", max_err=worst)
    return f"10 configurations x {F} frames{' (oriented)' if oriented else ''}, max err {worst:.2g}", {"max_err": worst}
