"""rwsdk-humanoids: first-party floating-base humanoid embodiments for rwsdk (G1, H1, Talos), as data.

Each robot is a directory ``robots/<id>/`` (``spec.toml``, ``README.md``, ``LICENSE``); its model file stays in
the wheel that ships it, and the generic humanoid (:mod:`rwsdk.embodiments.humanoid`) does the work. The entry
point ``<id> = "rwsdk_humanoids:<id>"`` names the zero-argument factory
:class:`rwsdk.embodiments.package.RobotPackage` makes from the directory name.
"""

from rwsdk.embodiments.package import RobotPackage

__getattr__, load_embodiment, robot_ids, robots_dir, embodiment_names = RobotPackage(__name__).exports()
__all__ = ["embodiment_names", "load_embodiment", "robot_ids", "robots_dir"]
