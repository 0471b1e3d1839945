"""Each arm's model loads from its wheel, has dof joints, sane limits, and an arm-sized reach."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import rwsdk
from rwsdk.embodiments.arm import ArmEmbodiment
from rwsdk.embodiments.model_source import resolve

# [m] bounds on the longest TCP distance from the base over random configurations (arm reach + TCP)
REACH = {"so100": (0.3, 0.6), "default": (0.75, 1.5)}


def test_model_loads_with_dof_joints(arm: ArmEmbodiment) -> None:
    m = arm.model
    assert m.nq == arm.spec.dof
    assert m.joint_names == arm.spec.joints
    assert m.source_format == arm.spec.model.format
    assert np.all(m.lower < m.upper)
    assert np.all(np.isfinite(m.velocity_limit)) and np.all(m.velocity_limit > 0)
    if arm.spec.velocity_limit is not None:
        assert np.allclose(m.velocity_limit, arm.spec.velocity_limit)


def test_home_and_neutral_within_limits(arm: ArmEmbodiment) -> None:
    m = arm.model
    assert m.within_limits(arm.spec.home)
    assert m.within_limits(m.neutral())
    assert not m.self_collision(arm.spec.home)


def test_home_points_the_gripper_down_near_the_object(arm: ArmEmbodiment) -> None:
    T = arm.model.fk(arm.spec.home)
    assert T[:3, 2] @ np.array([0, 0, -1.0]) > 0.95  # approach axis (TCP z) downwards
    assert np.linalg.norm(T[:3, 3]) < 0.6  # within 60 cm of the canonical origin


def test_reach_is_arm_sized(arm: ArmEmbodiment) -> None:
    rng = np.random.default_rng(3)
    m = arm.model
    base = m.base_pose
    Q = rng.uniform(np.maximum(m.lower, -np.pi), np.minimum(m.upper, np.pi), size=(1500, m.nq))
    P = m.fk_batch(Q)[:, :3, 3] - base[:3, 3]
    r = np.linalg.norm(P, axis=1).max()
    lo, hi = REACH.get(arm.name, REACH["default"])
    assert lo < r < hi, f"{arm.name}: max TCP distance from the base {r:.3f} m"


def test_fk_matches_pinocchio_on_the_full_file(arm: ArmEmbodiment) -> None:
    """Independent FK: the unreduced model straight from the wheel's file, ee frame, TCP, base."""
    s = arm.spec
    path, _ = resolve(s.model)
    full = pin.buildModelFromUrdf(str(path)) if s.model.format == "urdf" else pin.buildModelFromMJCF(str(path))
    data = full.createData()
    rng = np.random.default_rng(5)
    m = arm.model
    for _ in range(5):
        qa = rng.uniform(np.maximum(m.lower, -3), np.minimum(m.upper, 3))
        q = pin.neutral(full)
        for name, v in zip(s.joints, qa, strict=True):
            q[full.idx_qs[full.getJointId(name)]] = v
        for name, v in m.locked_values.items():
            q[full.idx_qs[full.getJointId(name)]] = v
        pin.framesForwardKinematics(full, data, q)
        fid = next(i for i, f in enumerate(full.frames) if f.name == s.ee_frame)
        ref = s.base.pose @ data.oMf[fid].homogeneous @ s.tcp
        assert np.allclose(m.fk(qa), ref, atol=1e-9)


def test_registry_serves_the_plugin(arm: ArmEmbodiment) -> None:
    plugin = rwsdk.get_plugin("embodiment", arm.name)
    assert isinstance(plugin, ArmEmbodiment) and plugin.name == arm.name
    info = plugin.info()
    for key in ("id", "kind", "maker", "dof", "licence", "tags", "model", "gripper", "base"):
        assert key in info
    assert info["model"]["wheel_version"] and info["model"]["format"] in ("urdf", "mjcf")
    assert info["dof"] == len(info["joints"])


def test_info_does_not_load_the_model() -> None:
    from rwsdk_arms import load_embodiment

    e = load_embodiment("panda")
    e.info()
    assert "model" not in vars(e)


def test_unknown_robot_is_a_typed_error() -> None:
    from rwsdk.errors import PluginNotFoundError
    from rwsdk_arms import load_embodiment

    with pytest.raises(PluginNotFoundError, match="ur5e"):
        load_embodiment("ur6")
