"""Core types: plain, validated, immutable data over time (struct of arrays)."""

from rwsdk.core.body import BodyTrack
from rwsdk.core.demo import Camera, HOIDemo, Segment
from rwsdk.core.frame import CanonicalFrame, transform_demo
from rwsdk.core.grasp import GESTURES, GraspAction
from rwsdk.core.hand import HandTrack
from rwsdk.core.object import ObjectTrack
from rwsdk.core.trajectory import RobotTrajectory

__all__ = [
    "GESTURES",
    "BodyTrack",
    "Camera",
    "CanonicalFrame",
    "GraspAction",
    "HOIDemo",
    "HandTrack",
    "ObjectTrack",
    "RobotTrajectory",
    "Segment",
    "transform_demo",
]
