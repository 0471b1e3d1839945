"""rwsdk-mujoco: MuJoCo simulator plugin (physical replay check, kinematic replay, offscreen rendering)."""

from rwsdk_mujoco.frame_grabber import QUALITIES, FrameGrabber, make_renderer
from rwsdk_mujoco.gripper_mjcf import attach_gripper, gripper_file
from rwsdk_mujoco.objects import ObjectGeometry, object_geometry
from rwsdk_mujoco.randomize import RandomizedView, VisualRandomization
from rwsdk_mujoco.render import offscreen_renderer, shadow_size
from rwsdk_mujoco.report import ReplayReport
from rwsdk_mujoco.simulator import MujocoSimulator
from rwsdk_mujoco.visual_copy import visual_copy

__all__ = [
    "QUALITIES",
    "FrameGrabber",
    "MujocoSimulator",
    "ObjectGeometry",
    "RandomizedView",
    "ReplayReport",
    "VisualRandomization",
    "attach_gripper",
    "gripper_file",
    "make_renderer",
    "object_geometry",
    "offscreen_renderer",
    "shadow_size",
    "visual_copy",
]
