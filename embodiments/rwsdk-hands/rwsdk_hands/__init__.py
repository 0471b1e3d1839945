"""rwsdk-hands: first-party dexterous-hand embodiments for rwsdk (and the UR5e + Inspire composite), as data.

Each hand is a directory ``robots/<id>/`` (``spec.toml``, ``README.md``, ``LICENSE``) serving both sides; its
model files stay in the wheels that ship them, and the generic hand (:mod:`rwsdk.embodiments.hand`) and
composite (:mod:`rwsdk.embodiments.composite`) do the work. The entry point ``<id>-<side> =
"rwsdk_hands:<id>_<side>"`` names the zero-argument factory :class:`rwsdk.embodiments.package.RobotPackage`
makes from the directory name and the side.
"""

from rwsdk.embodiments.package import RobotPackage

__getattr__, load_embodiment, robot_ids, robots_dir, embodiment_names = RobotPackage(__name__).exports()
__all__ = ["embodiment_names", "load_embodiment", "robot_ids", "robots_dir"]
