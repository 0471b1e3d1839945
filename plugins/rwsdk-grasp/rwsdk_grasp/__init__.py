"""rwsdk-grasp: first-party estimators for the RoboWheel hand -> parallel-gripper mapping.

Entry points (group ``rwsdk.estimators``):

- ``gripper_pose``: per-frame gripper pose from hand keypoints (whole-hand / finger-only
  constructions, kNN gesture classifier with hysteresis, blending at switches);
- ``grasp_state_object``: hold / open from the object moving rigidly with the hand;
- ``grasp_state_pinch``: hold / open from the pinch aperture;
- ``robowheel_grasp``: all of it combined into an :class:`rwsdk.GraspAction`.
"""

from rwsdk_grasp.classifier import GestureClassifier
from rwsdk_grasp.features import FEATURE_NAMES, hand_features
from rwsdk_grasp.grasp_object import GraspStateObject
from rwsdk_grasp.grasp_pinch import GraspStatePinch
from rwsdk_grasp.gripper_pose import GripperPoseEstimator, GripperPoses
from rwsdk_grasp.robowheel import RobowheelGrasp
from rwsdk_grasp.state import GraspState

__version__ = "0.1.0"

__all__ = [
    "FEATURE_NAMES",
    "GestureClassifier",
    "GraspState",
    "GraspStateObject",
    "GraspStatePinch",
    "GripperPoseEstimator",
    "GripperPoses",
    "RobowheelGrasp",
    "__version__",
    "hand_features",
]
