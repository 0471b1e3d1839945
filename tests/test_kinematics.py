"""RobotModel on real robot files from example-robot-data: FK against an independent URDF library,
Jacobians against finite differences on SE(3), the compiled numba chain against Pinocchio, limits,
joint selection / locking, TCP and base placement, self-collision and typed errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pinocchio", reason="the robotics extra (pin) is not installed")

from rwsdk.conventions import make_pose
from rwsdk.errors import (
    FileFormatError,
    FrameNotFoundError,
    JointNotFoundError,
    KinematicsError,
    MissingDependencyError,
    ShapeError,
)
from rwsdk.kinematics import RobotModel, example_robot, example_robot_data_dir

try:
    example_robot_data_dir()
except MissingDependencyError as exc:
    pytest.skip(f"example-robot-data is not installed: {exc}", allow_module_level=True)

PANDA = "panda_description/urdf/panda.urdf"
UR5 = "ur_description/urdf/ur5_robot.urdf"
ARMS = {"panda": (PANDA, "panda_hand_tcp", "panda_link0"), "ur5": (UR5, "tool0", "base_link")}


def rotation(rng: np.random.Generator) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.random(random_state=int(rng.integers(1 << 31))).as_matrix()


@pytest.fixture(scope="module", params=sorted(ARMS))
def arm(request: pytest.FixtureRequest) -> tuple[str, RobotModel]:
    rel, ee, _ = ARMS[request.param]
    return request.param, RobotModel.from_file(example_robot(rel), ee_frame=ee)


def test_example_robot_data_dir_finds_the_wheel_files() -> None:
    root = example_robot_data_dir()
    assert (root / PANDA).is_file() and (root / UR5).is_file()
    with pytest.raises(FileFormatError, match="not shipped"):
        example_robot("panda_description/urdf/no_such_robot.urdf")


def test_fk_matches_yourdfpy(arm: tuple[str, RobotModel]) -> None:
    yourdfpy = pytest.importorskip("yourdfpy")
    key, model = arm
    rel, ee, base = ARMS[key]
    urdf = yourdfpy.URDF.load(
        str(example_robot(rel)), load_meshes=False, build_collision_scene_graph=False, load_collision_meshes=False
    )
    rng = np.random.default_rng(7)
    for _ in range(10):
        q = rng.uniform(model.lower, model.upper)
        urdf.update_cfg(dict(zip(model.joint_names, q, strict=True)))
        np.testing.assert_allclose(model.fk(q), urdf.get_transform(ee, base), atol=1e-9)


def test_compiled_chain_matches_pinocchio(arm: tuple[str, RobotModel]) -> None:
    from rwsdk.kinematics.chain_kernels import fk_numba, jacobian_numba

    _, model = arm
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(model.lower, model.upper)
        np.testing.assert_allclose(fk_numba(model.chain, q), model.fk(q), atol=1e-12)
        np.testing.assert_allclose(jacobian_numba(model.chain, q), model.jacobian(q), atol=1e-12)


def test_jacobian_matches_finite_differences_on_se3(arm: tuple[str, RobotModel]) -> None:
    from scipy.spatial.transform import Rotation

    _, model = arm
    model = model.with_base(make_pose(rotation(np.random.default_rng(1)), [0.3, -0.2, 0.8]))
    rng = np.random.default_rng(11)
    h = 1e-6
    for _ in range(5):
        q = rng.uniform(model.lower + 0.01, model.upper - 0.01)
        J = model.jacobian(q)
        for i in range(model.nq):
            dq = np.zeros(model.nq)
            dq[i] = h
            Tp, Tm = model.fk(q + dq), model.fk(q - dq)
            lin = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
            ang = Rotation.from_matrix(Tp[:3, :3] @ Tm[:3, :3].T).as_rotvec() / (2 * h)
            np.testing.assert_allclose(J[:3, i], lin, atol=1e-6)
            np.testing.assert_allclose(J[3:, i], ang, atol=1e-6)


def test_limits_and_neutral_come_from_the_file() -> None:
    panda = RobotModel.from_file(example_robot(PANDA), ee_frame="panda_hand_tcp")
    assert panda.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    np.testing.assert_allclose(panda.lower, [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
    np.testing.assert_allclose(panda.upper, [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
    np.testing.assert_allclose(panda.velocity_limit, [2.175] * 4 + [2.61] * 3)
    q0 = panda.neutral()
    assert panda.within_limits(q0)
    # joint 4's neutral (0) is outside [-3.0718, -0.0698]: the midpoint replaces it
    assert q0[3] == pytest.approx(0.5 * (-3.0718 - 0.0698))
    assert panda.source_format == "urdf" and panda.nq == 7
    assert panda.locked_values == {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}


def test_tcp_offset_base_pose_and_with_base() -> None:
    rng = np.random.default_rng(5)
    tcp = make_pose(rotation(rng), [0.0, 0.01, 0.12])
    base = make_pose(rotation(rng), [0.5, 0.2, 0.75])
    plain = RobotModel.from_file(example_robot(UR5), ee_frame="tool0")
    placed = RobotModel.from_file(example_robot(UR5), ee_frame="tool0", tcp_offset=tcp, base_pose=base)
    moved = plain.with_base(base)
    for _ in range(5):
        q = rng.uniform(plain.lower, plain.upper)
        np.testing.assert_allclose(placed.fk(q), base @ plain.fk(q) @ tcp, atol=1e-12)
        np.testing.assert_allclose(moved.fk(q), base @ plain.fk(q), atol=1e-12)
    np.testing.assert_allclose(plain.fk(np.zeros(6)), RobotModel.from_file(example_robot(UR5), ee_frame="tool0").fk(np.zeros(6)))


def test_joint_subset_locks_the_rest_at_given_values() -> None:
    full = RobotModel.from_file(example_robot(PANDA), ee_frame="panda_hand_tcp")
    six = RobotModel.from_file(
        example_robot(PANDA), ee_frame="panda_hand_tcp", joints=full.joint_names[:6], locked={"panda_joint7": 0.5}
    )
    assert six.nq == 6 and six.locked_values["panda_joint7"] == 0.5
    rng = np.random.default_rng(2)
    q = rng.uniform(full.lower, full.upper)
    q[6] = 0.5
    np.testing.assert_allclose(six.fk(q[:6]), full.fk(q), atol=1e-12)
    # a reordered joint list changes q's order, not the kinematics
    order = list(reversed(full.joint_names))
    rev = RobotModel.from_file(example_robot(PANDA), ee_frame="panda_hand_tcp", joints=order)
    np.testing.assert_allclose(rev.fk(q[::-1]), full.fk(q), atol=1e-12)
    np.testing.assert_allclose(rev.jacobian(q[::-1]), full.jacobian(q)[:, ::-1], atol=1e-12)


def test_self_collision_flags_folded_arm_not_neutral() -> None:
    panda = RobotModel.from_file(example_robot(PANDA), ee_frame="panda_hand_tcp")
    assert panda.has_collision_geometry
    assert not panda.self_collision(panda.neutral())
    rng = np.random.default_rng(0)
    hits = [q for q in rng.uniform(panda.lower, panda.upper, size=(300, 7)) if panda.self_collision(q)]
    assert 0 < len(hits) < 300
    pairs = panda.colliding_pairs(hits[0])
    assert pairs and all(a.split("_")[0:2] != b.split("_")[0:2] for a, b in pairs)


def test_bad_inputs_raise_typed_errors(tmp_path) -> None:
    path = example_robot(PANDA)
    with pytest.raises(FrameNotFoundError, match="panda_hand_tcpx"):
        RobotModel.from_file(path, ee_frame="panda_hand_tcpx")
    with pytest.raises(JointNotFoundError, match="elbow"):
        RobotModel.from_file(path, ee_frame="panda_hand_tcp", joints=["panda_joint1", "elbow"])
    with pytest.raises(KinematicsError, match="both controlled and locked"):
        RobotModel.from_file(path, ee_frame="panda_hand_tcp", locked={"panda_joint1": 0.0})
    with pytest.raises(FileFormatError, match="does not exist"):
        RobotModel.from_file(tmp_path / "missing.urdf", ee_frame="x")
    bad = tmp_path / "robot.obj"
    bad.write_text("v 0 0 0\n")
    with pytest.raises(FileFormatError, match="unknown robot model format"):
        RobotModel.from_file(bad, ee_frame="x")
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='r'><link name='a'/><joint name='j' type='revolute'><parent link='a'/>")
    with pytest.raises(FileFormatError):
        RobotModel.from_file(broken, ee_frame="a")
    model = RobotModel.from_file(path, ee_frame="panda_hand_tcp")
    with pytest.raises(ShapeError, match=r"\(7,\)"):
        model.fk(np.zeros(6))
    with pytest.raises(ShapeError):
        RobotModel.from_file(path, ee_frame="panda_hand_tcp", tcp_offset=np.eye(3))


def test_mjcf_compiled_by_mujoco_matches_the_urdf(tmp_path) -> None:
    mujoco = pytest.importorskip("mujoco")
    from rwsdk.ik.mujoco_model import urdf_for_mujoco

    urdf = RobotModel.from_file(example_robot(PANDA), ee_frame="panda_hand_tcp")
    mj = mujoco.MjModel.from_xml_string(urdf_for_mujoco(urdf.urdf_xml))
    xml = tmp_path / "panda.xml"
    mujoco.mj_saveLastXML(str(xml), mj)
    mjcf = RobotModel.from_file(xml, ee_frame="panda_hand_tcp", joints=urdf.joint_names)
    assert mjcf.source_format == "mjcf" and not mjcf.has_collision_geometry
    assert not mjcf.self_collision(mjcf.neutral())
    np.testing.assert_allclose(mjcf.lower, urdf.lower)
    rng = np.random.default_rng(4)
    for q in rng.uniform(urdf.lower, urdf.upper, size=(5, 7)):
        np.testing.assert_allclose(mjcf.fk(q), urdf.fk(q), atol=1e-5)  # saved XML rounds quaternions


def test_xacro_with_package_dirs_and_missing_meshes_warning(tmp_path) -> None:
    pytest.importorskip("xacro")
    from rwsdk.kinematics import example_robot_data_package_dir

    xacro = tmp_path / "panda_on_mount.urdf.xacro"
    xacro.write_text(
        '<robot name="panda_x" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
        '  <xacro:property name="base_z" value="0.1"/>\n  <link name="world"/>\n'
        '  <joint name="mount" type="fixed"><parent link="world"/><child link="panda_link0"/>'
        '<origin xyz="0 0 ${base_z}" rpy="0 0 0"/></joint>\n'
        f'  <xacro:include filename="{example_robot(PANDA)}"/>\n</robot>\n'
    )
    mounted = RobotModel.from_file(xacro, ee_frame="panda_hand_tcp", package_dirs=[str(example_robot_data_package_dir())])
    plain = RobotModel.from_file(example_robot(PANDA), ee_frame="panda_hand_tcp")
    q = np.random.default_rng(9).uniform(plain.lower, plain.upper)
    np.testing.assert_allclose(mounted.fk(q), make_pose(np.eye(3), [0, 0, 0.1]) @ plain.fk(q), atol=1e-12)
    assert mounted.has_collision_geometry and mounted.source_format == "urdf"
    # without package_dirs the include is outside the xacro's folder: refused (the trust model, docs/add_your_robot.md)
    with pytest.raises(FileFormatError, match="outside the robot's folders"):
        RobotModel.from_file(xacro, ee_frame="panda_hand_tcp")
    # with only the include's folder the meshes cannot be found: kinematics work, collisions are off, and it says so
    with pytest.warns(UserWarning, match="self-collision checks are off"):
        blind = RobotModel.from_file(xacro, ee_frame="panda_hand_tcp", package_dirs=[str(Path(example_robot(PANDA)).parent)])
    assert not blind.has_collision_geometry and "could not be found" in blind.collision_info


def test_hull_broad_phase_gives_the_mesh_answer() -> None:
    import pinocchio as pin

    for rel, ee, _ in ARMS.values():
        model = RobotModel.from_file(example_robot(rel), ee_frame=ee)
        checker = model._collision
        rng = np.random.default_rng(6)
        Q = rng.uniform(model.lower, model.upper, size=(150, model.nq))
        fast = np.array([model.self_collision(q) for q in Q])
        data, gdata = checker.model.createData(), pin.GeometryData(checker.geometry)
        meshes = np.array([pin.computeCollisions(checker.model, data, checker.geometry, gdata, model.to_pin(q), True) for q in Q])
        np.testing.assert_array_equal(fast, meshes)
        assert 0 < meshes.sum() < len(Q)


def test_pickle_round_trip_keeps_kinematics_and_base() -> None:
    import pickle

    model = RobotModel.from_file(example_robot(UR5), ee_frame="tool0", tcp_offset=make_pose(np.eye(3), [0, 0, 0.15]))
    placed = model.with_base(make_pose(rotation(np.random.default_rng(8)), [0.4, 0.0, 0.7]))
    back = pickle.loads(pickle.dumps(placed))
    q = np.random.default_rng(8).uniform(model.lower, model.upper)
    np.testing.assert_allclose(back.fk(q), placed.fk(q), atol=1e-12)
    assert back.joint_names == model.joint_names and back.has_collision_geometry
    assert back.self_collision(q) == placed.self_collision(q)
