"""The generic embodiments, side by side, and the one robot-directory format they are built from.

A robot is a directory (``spec.toml`` + ``README.md`` + ``LICENSE``) whose ``kind`` picks the generic embodiment:

- :mod:`rwsdk.embodiments.arm`: arm + parallel gripper (kind ``arm``);
- :mod:`rwsdk.embodiments.hand`: dexterous hand, both sides in one directory (kind ``hand``);
- :mod:`rwsdk.embodiments.humanoid`: floating-base humanoid (kind ``humanoid``);
- :mod:`rwsdk.embodiments.composite`: an arm carrying a hand (kind ``arm+hand``).

The toolkit they share: :mod:`rwsdk.embodiments.spec` (ONE spec loader, :func:`load_spec`),
:mod:`rwsdk.embodiments.package` (a distribution of robot directories as data, :class:`RobotPackage`),
:mod:`rwsdk.embodiments.robot_dir` (the shared keys), :mod:`rwsdk.embodiments.toml_table` (typed spec tables),
:mod:`rwsdk.embodiments.model_source` (a model file inside the installed wheel that ships it) and
:mod:`rwsdk.embodiments.urdf_patch`. Nothing here imports Pinocchio or MuJoCo at import time.
"""

from rwsdk.embodiments.package import RobotPackage, load_directory
from rwsdk.embodiments.spec import load_spec

__all__ = ["RobotPackage", "load_directory", "load_spec"]
