"""The arm + hand composite spec (kind ``arm+hand``): which arm, which hand, the sides and the mount.

``arm`` and ``hand`` are robot references ``"<package>:<id>"`` (:mod:`rwsdk.embodiments.package`), resolved to
their robot directories when the spec is read, so a spec naming a robot that is not installed fails here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import HAND_SIDES
from rwsdk.embodiments.reference import resolve_reference
from rwsdk.embodiments.robot_dir import RobotHeader
from rwsdk.embodiments.toml_table import Table, pose_from, req, req_strs
from rwsdk.errors import FileFormatError

MOUNTS = ("model-root",)


@dataclass(frozen=True)
class CompositeSpec:
    """An arm carrying one side of a hand on its flange.

    Attributes:
        arm_directory, hand_directory: the robot directories of the arm (kind ``arm``) and the hand (kind ``hand``).
        mount: where the palm sits on the flange; ``"model-root"``: the hand model file's world frame is placed on
            the flange (at ``mount_offset``), so the palm sits there at its pose in that file (hand models written to
            be attached at a flange, as robosuite's are).
        mount_offset: (4, 4) the pose of the hand model file's world frame in the flange frame ([m]), from the
            optional ``[mount_offset]`` table (``xyz`` [m] + ``rpy`` [rad], URDF order, or a 4x4 ``matrix``);
            identity when absent. The palm's pose on the flange is ``mount_offset @ T_file_palm``.
    """

    directory: Path
    id: str
    name: str
    maker: str
    licence: str
    tags: tuple[str, ...]
    arm_directory: Path
    hand_directory: Path
    sides: tuple[str, ...]
    mount: str
    mount_offset: NDArray[np.float64] = field(default_factory=lambda: np.eye(4))
    kind: str = "arm+hand"

    @property
    def spec_path(self) -> Path:
        return self.directory / "spec.toml"


def from_tables(top: Table, header: RobotHeader) -> CompositeSpec:
    """The composite tables of a spec whose shared keys are ``header`` (called by :func:`rwsdk.embodiments.spec.load_spec`).

    Raises:
        FileFormatError: a key is missing or malformed, or a reference names no installed robot directory.
    """
    sides = tuple(req_strs(top, "sides"))
    if not sides or not set(sides) <= set(HAND_SIDES):
        raise FileFormatError(top.path, f"sides must be among {HAND_SIDES}, got {list(sides)}")
    mount = req(top, "mount", str)
    if mount not in MOUNTS:
        raise FileFormatError(top.path, f"mount must be one of {MOUNTS}, got {mount!r}")
    offset = pose_from(top.sub("mount_offset")) if "mount_offset" in top.data else np.eye(4)
    return CompositeSpec(
        **header.fields(),
        arm_directory=resolve_reference(req(top, "arm", str), top.path, "arm"),
        hand_directory=resolve_reference(req(top, "hand", str), top.path, "hand"),
        sides=sides,
        mount=mount,
        mount_offset=offset,
    )
