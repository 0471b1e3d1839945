"""rwsdk-arms: first-party arm + parallel-gripper embodiments for rwsdk, as data.

Each robot is a directory ``robots/<id>/`` (``spec.toml``, ``README.md``, ``LICENSE``); its model file stays in
the wheel that ships it, and the generic arm (:mod:`rwsdk.embodiments.arm`) does the work. The entry point
``<id> = "rwsdk_arms:<id>"`` names the zero-argument factory :class:`rwsdk.embodiments.package.RobotPackage`
makes from the directory name, so adding a robot is adding a directory (plus its entry-point line).
"""

from rwsdk.embodiments.package import RobotPackage

__getattr__, load_embodiment, robot_ids, robots_dir, embodiment_names = RobotPackage(__name__).exports()
__all__ = ["embodiment_names", "load_embodiment", "robot_ids", "robots_dir"]
