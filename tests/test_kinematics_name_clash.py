"""A URDF link and joint with the same name (SO-100: ``gripper``): Pinocchio refuses to reduce / look up the frame
with an untyped ValueError; rwsdk raises a FileFormatError naming the clash and the fix, wherever a model loads."""

from __future__ import annotations

import dataclasses

import pytest

pytest.importorskip("pinocchio", reason="the robotics extra (pin) is not installed")

from rwsdk.errors import FileFormatError, MissingDependencyError
from rwsdk.kinematics import RobotModel, example_robot, example_robot_data_dir, example_robot_data_package_dir
from rwsdk.kinematics.loading import frame_name_clashes, typed_frame_clash

try:
    example_robot_data_dir()
except MissingDependencyError as exc:
    pytest.skip(f"example-robot-data is not installed: {exc}", allow_module_level=True)

SO100 = "so_arm_description/urdf/so100.urdf"
ARM = ["shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll"]


def test_robot_model_names_the_clash_and_the_fix() -> None:
    for ee, joints in (("jaw", None), ("gripper", ARM)):
        with pytest.raises(FileFormatError, match=r"share the name 'gripper'.*rename_links = \{ gripper = \"gripper_link\" \}"):
            RobotModel.from_file(example_robot(SO100), ee_frame=ee, joints=joints)


def test_the_clash_is_what_pinocchio_trips_on() -> None:
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(example_robot(SO100)))
    assert frame_name_clashes(model) == {"gripper": ("BODY", "JOINT")}
    with pytest.raises(ValueError, match="Several frames match") as info:
        pin.buildReducedModel(model, [], pin.neutral(model))
    typed = typed_frame_clash(info.value, "so100.urdf")
    assert isinstance(typed, FileFormatError) and "'gripper'" in str(typed)
    assert typed_frame_clash(ValueError("another problem"), "so100.urdf") is None
    assert frame_name_clashes(pin.buildModelFromUrdf(str(example_robot("ur_description/urdf/ur5_robot.urdf")))) == {}


def test_renamed_copy_loads() -> None:
    from rwsdk.embodiments.urdf_patch import rename_links

    copy = rename_links(example_robot(SO100), {"gripper": "gripper_link"})
    model = RobotModel.from_file(copy, ee_frame="gripper_link", joints=ARM, package_dirs=[example_robot_data_package_dir()])
    assert model.joint_names == tuple(ARM)


def test_a_hand_whose_link_takes_a_joint_name_gets_the_typed_error() -> None:
    hands = pytest.importorskip("rwsdk_hands")
    from rwsdk.embodiments.urdf_patch import rename_links

    emb = hands.load_embodiment("allegro-right")
    sd = emb.side_spec
    src = example_robot("allegro_hand_description/urdf/allegro_right_hand.urdf")
    clashing = rename_links(src, {"link_3.0_tip": "joint_3.0_tip"})  # the index tip link takes its fixed joint's name
    points = tuple(dataclasses.replace(p, frame="joint_3.0_tip") if p.frame == "link_3.0_tip" else p for p in sd.points)
    side = dataclasses.replace(sd, model=dataclasses.replace(sd.model, path=str(clashing)), points=points)
    bad = type(emb)(dataclasses.replace(emb.spec, sides={**emb.spec.sides, emb.side: side}), emb.side)
    with pytest.raises(FileFormatError, match=r"share the name 'joint_3\.0_tip'"):
        _ = bad.kinematics
