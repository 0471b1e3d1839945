"""The jitted FK and point Jacobians against Pinocchio, and the exact mimic reduction."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from rwsdk.embodiments.hand import HandEmbodiment
from rwsdk.embodiments.hand.kernels import points_and_jacobians, points_only
from rwsdk.embodiments.spec import load_spec
from rwsdk.errors import JointNotFoundError
from rwsdk_hands import robots_dir

from hands_testlib import HANDS, embodiment


def _args(emb: HandEmbodiment):
    k = emb.kinematics
    return k.A, k.b, k.parents, k.placements, k.axes, k.ancestors, k.point_joint, k.point_local


@pytest.mark.parametrize("name", HANDS)
def test_jitted_points_match_pinocchio(name: str) -> None:
    emb = embodiment(name)
    lo, hi = emb.joint_limits()
    q = np.random.default_rng(1).uniform(lo, hi, size=(20, len(lo)))
    ref = emb.points(q)
    mine = np.array([points_and_jacobians(qi, *_args(emb))[0] for qi in q])
    assert np.abs(mine - ref).max() < 1e-10
    k = emb.kinematics
    only = np.array([points_only(qi, k.A, k.b, k.parents, k.placements, k.axes, k.point_joint, k.point_local) for qi in q])
    assert np.abs(only - ref).max() < 1e-10
    assert np.ptp(ref, axis=0).max() > 0.02  # the points do move


@pytest.mark.parametrize("name", HANDS)
def test_jacobians_match_finite_differences_and_pinocchio(name: str) -> None:
    import pinocchio as pin

    emb = embodiment(name)
    k = emb.kinematics
    lo, hi = emb.joint_limits()
    q = np.random.default_rng(2).uniform(lo + 0.05, hi - 0.05)
    _pts, jac = points_and_jacobians(q, *_args(emb))
    eps = 1e-6
    fd = np.stack(
        [(emb.points((q + eps * e)[None])[0] - emb.points((q - eps * e)[None])[0]) / (2 * eps) for e in np.eye(len(q))], axis=-1
    )
    assert np.abs(jac - fd).max() < 1e-7
    # Pinocchio's analytic frame Jacobian (LOCAL_WORLD_ALIGNED, expressed in the palm frame) at the tip of the thumb
    m, data = k.model, k.model.createData()
    sd = emb.side_spec
    i = next(j for j, p in enumerate(sd.points) if p.is_tip and p.finger == "thumb")
    fid = m.getFrameId(sd.points[i].frame)
    qf = k.full(q)
    pin.computeJointJacobians(m, data, qf)
    pin.framesForwardKinematics(m, data, qf)
    Jf = pin.getFrameJacobian(m, data, fid, pin.LOCAL_WORLD_ALIGNED)
    R_palm = (data.oMf[k.palm_frame]).rotation
    offset = data.oMf[fid].rotation @ sd.points[i].xyz
    lin = Jf[:3] - pin.skew(offset) @ Jf[3:]  # velocity of the offset point
    assert np.abs(R_palm.T @ lin @ k.A - jac[i]).max() < 1e-9


def _with_mimic(tmp_path: Path) -> Path:
    d = tmp_path / "allegro"
    shutil.copytree(robots_dir() / "allegro", d)
    text = (d / "spec.toml").read_text()
    mimic = 'mimic = [{ joint = "joint_3.0", driver = "joint_2.0", multiplier = 0.8, offset = 0.05 }]\n'
    (d / "spec.toml").write_text(text.replace("[right.model]", mimic + "\n[right.model]", 1))
    return d


def test_mimic_joint_is_reduced_exactly(tmp_path: Path) -> None:
    emb = HandEmbodiment(load_spec(_with_mimic(tmp_path)), "right")
    k = emb.kinematics
    assert "joint_3.0" not in k.names and len(k.names) == 15
    lo, hi = emb.joint_limits()
    full_lo = k.model.lowerPositionLimit
    i2, i3 = k.joint_names.index("joint_2.0"), k.joint_names.index("joint_3.0")
    # the driver's range is cut so the mimic joint stays within its own limits
    assert lo[k.names.index("joint_2.0")] == pytest.approx(max(full_lo[i2], (full_lo[i3] - 0.05) / 0.8))
    q = np.random.default_rng(3).uniform(lo, hi, size=(10, len(lo)))
    qf = k.full(q)
    assert np.allclose(qf[:, i3], 0.8 * qf[:, i2] + 0.05)
    mine = np.array([points_and_jacobians(qi, *_args(emb))[0] for qi in q])
    assert np.abs(mine - emb.points(q)).max() < 1e-10
    # the solver output, mapped to the full model, keeps the coupling exactly
    from hands_testlib import synthetic_local

    res = emb.solve_keypoints(synthetic_local(emb, q), objective="position", max_iter=100)
    qf = k.full(res.q)
    assert np.abs(qf[:, i3] - (0.8 * qf[:, i2] + 0.05)).max() < 1e-12


def test_mimic_of_unknown_joint_is_a_joint_error(tmp_path: Path) -> None:
    d = _with_mimic(tmp_path)
    (d / "spec.toml").write_text((d / "spec.toml").read_text().replace('joint = "joint_3.0"', 'joint = "joint_99"'))
    with pytest.raises(JointNotFoundError, match="joint_99"):
        _ = HandEmbodiment(load_spec(d), "right").kinematics
