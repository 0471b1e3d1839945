"""rwsdk-mujoco: MuJoCo simulator plugin (physical replay check, kinematic replay, offscreen rendering)."""

from rwsdk_mujoco.frame_grabber import FrameGrabber
from rwsdk_mujoco.gripper_mjcf import attach_gripper, gripper_file
from rwsdk_mujoco.randomize import RandomizedView, VisualRandomization
from rwsdk_mujoco.render import offscreen_renderer, shadow_size
from rwsdk_mujoco.report import ReplayReport
from rwsdk_mujoco.simulator import MujocoSimulator

__all__ = [
    "FrameGrabber",
    "MujocoSimulator",
    "RandomizedView",
    "ReplayReport",
    "VisualRandomization",
    "attach_gripper",
    "gripper_file",
    "offscreen_renderer",
    "shadow_size",
]
