"""Kinematics layer shared by every embodiment: robot models (Pinocchio), compiled chains, assets.

Importing this package is light; Pinocchio / coal load when a model is built.
"""

from rwsdk.kinematics.assets import example_robot, example_robot_data_dir, example_robot_data_package_dir
from rwsdk.kinematics.model import RobotModel

__all__ = ["RobotModel", "example_robot", "example_robot_data_dir", "example_robot_data_package_dir"]
