"""One body-joint alias table for the canonical frame and the humanoids, across skeleton namings."""

from __future__ import annotations

import numpy as np
import pytest

import rwsdk
from rwsdk.body_joints import BODY_JOINTS, find_joints, match_joints, normalize
from rwsdk.errors import CanonicalFrameError, ValidationError

RIGS = {
    "bvh11": ["Hips", "LeftHip", "LeftKnee", "LeftAnkle", "LeftToe", "RightHip", "RightKnee", "RightAnkle", "RightToe",
              "LeftShoulder", "LeftElbow", "LeftWrist", "RightShoulder", "RightElbow", "RightWrist"],
    "lafan1": ["Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToe", "RightUpLeg", "RightLeg", "RightFoot", "RightToe",
               "Spine", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "RightShoulder", "RightArm", "RightForeArm",
               "RightHand"],
    "mixamo": [f"mixamorig:{n}" for n in ("Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RightUpLeg",
               "RightLeg", "RightFoot", "RightToeBase", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand",
               "RightShoulder", "RightArm", "RightForeArm", "RightHand")],
    "smplh": ["pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle",
              "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head",
              "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist"],
    "cc_base": ["RL_BoneRoot", "CC_Base_Hip", "CC_Base_Pelvis", "CC_Base_L_Thigh", "CC_Base_L_Calf", "CC_Base_L_Foot",
                "CC_Base_L_ToeBase", "CC_Base_R_Thigh", "CC_Base_R_Calf", "CC_Base_R_Foot", "CC_Base_R_ToeBase",
                "CC_Base_L_Clavicle", "CC_Base_L_Upperarm", "CC_Base_L_Forearm", "CC_Base_L_Hand", "CC_Base_R_Clavicle",
                "CC_Base_R_Upperarm", "CC_Base_R_Forearm", "CC_Base_R_Hand"],
    "biped": ["Bip01", "Bip01 Pelvis", "Bip01 L Thigh", "Bip01 L Calf", "Bip01 L Foot", "Bip01 L Toe0", "Bip01 R Thigh",
              "Bip01 R Calf", "Bip01 R Foot", "Bip01 R Toe0", "Bip01 L Clavicle", "Bip01 L UpperArm", "Bip01 L Forearm",
              "Bip01 L Hand", "Bip01 R Clavicle", "Bip01 R UpperArm", "Bip01 R Forearm", "Bip01 R Hand"],
    "unreal": ["root", "pelvis", "thigh_l", "calf_l", "foot_l", "ball_l", "thigh_r", "calf_r", "foot_r", "ball_r",
               "clavicle_l", "upperarm_l", "lowerarm_l", "hand_l", "clavicle_r", "upperarm_r", "lowerarm_r", "hand_r"],
}  # fmt: skip
EXPECTED = {  # the rig's name of each body joint (the rest follow the same pattern on the right side)
    "bvh11": {"pelvis": "Hips", "left_toe": "LeftToe", "left_shoulder": "LeftShoulder", "right_wrist": "RightWrist"},
    "lafan1": {"left_ankle": "LeftFoot", "left_toe": "LeftToe", "left_shoulder": "LeftArm", "right_elbow": "RightForeArm"},
    "mixamo": {"left_toe": "mixamorig:LeftToeBase", "right_shoulder": "mixamorig:RightArm"},
    "smplh": {"left_ankle": "left_ankle", "left_toe": "left_foot", "left_shoulder": "left_shoulder"},
    "cc_base": {"pelvis": "CC_Base_Pelvis", "left_knee": "CC_Base_L_Calf", "right_shoulder": "CC_Base_R_Upperarm"},
    "biped": {"pelvis": "Bip01 Pelvis", "left_toe": "Bip01 L Toe0", "right_elbow": "Bip01 R Forearm"},
    "unreal": {"pelvis": "pelvis", "left_toe": "ball_l", "right_shoulder": "upperarm_r", "right_wrist": "hand_r"},
}


@pytest.mark.parametrize("rig", sorted(RIGS))
def test_every_body_joint_is_found_once_in_each_rig(rig: str) -> None:
    names = tuple(RIGS[rig])
    idx = match_joints(names, BODY_JOINTS)
    assert set(idx) == set(BODY_JOINTS) and len(set(idx.values())) == len(BODY_JOINTS)
    for joint, name in EXPECTED[rig].items():
        assert names[idx[joint]] == name, (joint, names[idx[joint]])


def test_normalize_drops_separators_namespaces_and_rig_prefixes() -> None:
    assert normalize("mixamorig:LeftUpLeg") == normalize("Left_Up-Leg") == "leftupleg"
    assert normalize("CC_Base_L_Thigh") == normalize("Bip01 L Thigh") == "lthigh"
    assert normalize("Bip01") == "bip01"  # a bare prefix is a name, not a prefix


def test_missing_joints_are_typed_errors_that_list_the_names() -> None:
    with pytest.raises(ValidationError, match="left_knee") as exc:
        match_joints(("Hips", "Chest"), ("pelvis", "left_knee"))
    assert "Chest" in str(exc.value)
    with pytest.raises(ValidationError, match="body joints"):
        match_joints(("Hips",), ("nose",))
    assert find_joints(("Hips",), ("left_hip",)) is None


def test_canonical_frame_of_an_unknown_skeleton_names_its_joints() -> None:
    names = ("Root", "ThighA", "ThighB", "ArmA", "ArmB")
    t = np.arange(3) / 30.0
    pos = np.tile(np.array([[0, 0, 1.0], [0.1, 0, 0.9], [-0.1, 0, 0.9], [0.2, 0, 1.4], [-0.2, 0, 1.4]]), (3, 1, 1))
    demo = rwsdk.HOIDemo(timestamps=t, body=rwsdk.BodyTrack(names, t, pos), frame="world")
    with pytest.raises(CanonicalFrameError, match="ThighA"):
        rwsdk.canonicalize(demo)
