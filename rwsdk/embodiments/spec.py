"""ONE loader for every robot directory, whatever its kind.

A robot directory holds ``spec.toml``, ``README.md`` and ``LICENSE``. Every spec starts with the shared keys
(:class:`rwsdk.embodiments.robot_dir.RobotHeader`: ``id``, ``kind``, ``name``, ``maker``, ``licence``, ``tags``);
``kind`` picks the tables that follow:

- ``arm`` (:class:`rwsdk.embodiments.arm.ArmSpec`): ``dof [model] [kinematics] [tcp] [gripper] [base] [retarget]``,
  optional ``[sim] [grasp]``;
- ``hand`` (:class:`rwsdk.embodiments.hand.HandSpec`): ``fingers sides scaling [retarget]`` and one ``[right]`` /
  ``[left]`` table per side;
- ``humanoid`` (:class:`rwsdk.embodiments.humanoid.HumanoidSpec`): ``dof [model] [kinematics] [body_map] [feet]
  [retarget]``, optional ``[hands]``;
- ``arm+hand`` (:class:`rwsdk.embodiments.composite.CompositeSpec`): ``arm hand sides mount`` (robot references,
  :mod:`rwsdk.embodiments.package`).

Every problem raises :class:`rwsdk.errors.FileFormatError` naming the spec file and the key.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from rwsdk.embodiments.robot_dir import open_robot_directory
from rwsdk.errors import FileFormatError

if TYPE_CHECKING:
    from rwsdk.embodiments.arm.spec import ArmSpec
    from rwsdk.embodiments.composite.spec import CompositeSpec
    from rwsdk.embodiments.hand.spec import HandSpec
    from rwsdk.embodiments.humanoid.spec import HumanoidSpec

    Spec = ArmSpec | HandSpec | HumanoidSpec | CompositeSpec

KINDS = ("arm", "hand", "humanoid", "arm+hand")


def _kind_tables(kind: str) -> Any:
    """The ``from_tables(top, header)`` of ``kind`` (the kind modules import nothing heavy)."""
    if kind == "arm":
        from rwsdk.embodiments.arm.spec import from_tables
    elif kind == "hand":
        from rwsdk.embodiments.hand.spec import from_tables
    elif kind == "humanoid":
        from rwsdk.embodiments.humanoid.spec import from_tables
    else:
        from rwsdk.embodiments.composite.spec import from_tables
    return from_tables


def load_spec(directory: str | Path, kind: str | None = None) -> Spec:
    """Read and validate ``directory/spec.toml`` into the spec type of its ``kind``.

    Args:
        directory: the robot directory.
        kind: the kind the caller needs (``"arm"``, ``"hand"``, ``"humanoid"``, ``"arm+hand"``); None = any.

    Raises:
        FileFormatError: a required file or key is missing, a value has the wrong type or shape, the kind is
            unknown, or it is not ``kind``.
    """
    top, header = open_robot_directory(Path(directory))
    if header.kind not in KINDS:
        raise FileFormatError(top.path, f"kind must be one of {', '.join(KINDS)}, got {header.kind!r}")
    if kind is not None and header.kind != kind:
        raise FileFormatError(top.path, f"kind must be {kind!r} for this embodiment, got {header.kind!r}")
    return _kind_tables(header.kind)(top, header)
