"""The ``frame_kinematics`` capability: hands and humanoids run the kinematic checks (not skip them)."""

from __future__ import annotations

import conformance_helpers as helpers
import pytest

from rwsdk.conformance.frames import FrameKinematics, FrameRetargeting, ModelFrames, frame_kinematics
from rwsdk.errors import PluginError
from rwsdk.plugins.registry import default_registry

FRAME_CHECKS = (
    "embodiment.neutral_within_limits",
    "embodiment.fk_deterministic",
    "embodiment.jacobian_fd",
    "embodiment.ik_roundtrip",
    "embodiment.unreachable_within_limits",
    "embodiment.typed_errors",
    "embodiment.trajectory_roundtrip",
)
EMBODIMENTS = ("allegro-right", "inspire-right", "ability-right", "shadow-right", "g1", "h1", "talos")


def _report(name: str):
    report = helpers.first_party_report("embodiment", name, "")
    if isinstance(report, PluginError):
        pytest.skip(f"{name} does not load: {report}")
    return report


@pytest.mark.parametrize("name", EMBODIMENTS)
def test_kinematic_checks_run_on_hands_and_humanoids(name: str) -> None:
    report = _report(name)
    assert "frame_kinematics" in report.capabilities and "kinematics" not in report.capabilities
    statuses = {c: report.result(c).status for c in FRAME_CHECKS}
    assert statuses == dict.fromkeys(FRAME_CHECKS, "pass"), report.table()
    rt = report.result("embodiment.ik_roundtrip").details
    assert rt["configurations"] == 40 and rt["rate"] >= 0.95 and rt["outside_limits"] == 0  # Context.samples_n
    assert rt["err_mean_m"] <= rt["tol_mean_m"]
    assert report.result("embodiment.jacobian_fd").details["max_err"] < 1e-5
    assert report.result("common.performance").details["fk_ms"] > 0


@pytest.mark.parametrize("name", ("allegro-right", "g1"))
def test_adapters_have_the_protocol_surface(name: str) -> None:
    fk = default_registry().get("embodiment", name).conformance_kinematics()
    assert isinstance(fk, FrameKinematics) and isinstance(fk, FrameRetargeting)
    assert set(fk.roundtrip_frames) <= set(fk.frame_names)
    assert len(fk.lower) == len(fk.joint_names) == fk.frame_jacobians(fk.neutral()).shape[2]


def test_composites_without_the_capability_still_skip_with_the_reason() -> None:
    report = _report("ur5e-inspire-right")
    r = report.result("embodiment.fk_deterministic")
    assert r.status == "skip" and "kinematics or frame_kinematics" in r.reason


def test_robot_model_implements_the_same_protocol() -> None:
    """One protocol for every kind: an arm's RobotModel is a FrameKinematics (its TCP, oriented) and the checks reach
    it through ModelFrames, whose frames are the model's own FK and Jacobian."""
    import numpy as np

    arm = default_registry().get("embodiment", "panda")
    m = arm.model
    assert isinstance(m, FrameKinematics) and m.frame_names == (m.ee_frame,) and m.oriented
    fk = frame_kinematics(arm)
    assert isinstance(fk, ModelFrames) and isinstance(fk, FrameRetargeting) and fk.residual_frame == m.ee_frame
    q = m.neutral()
    T, J = m.fk(q), m.jacobian(q)
    assert np.array_equal(fk.frame_positions(q), T[None, :3, 3]) and np.array_equal(fk.frame_rotations(q), T[None, :3, :3])
    assert np.array_equal(fk.frame_jacobians(q), J[None, :3]) and np.array_equal(fk.frame_angular_jacobians(q), J[None, 3:])
    traj = fk.retarget_frames(fk.frame_positions(q)[None], fk.frame_rotations(q)[None])
    assert traj.num_frames == 1 and bool(np.asarray(traj.converged)[0])
