"""rwsdk-mujoco: MuJoCo simulator plugin (physical replay check, kinematic replay, offscreen rendering)."""

from rwsdk_mujoco.report import ReplayReport
from rwsdk_mujoco.simulator import MujocoSimulator

__all__ = ["MujocoSimulator", "ReplayReport"]
