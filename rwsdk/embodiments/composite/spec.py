"""The arm + hand composite spec (kind ``arm+hand``): which arm, which hand, the sides and the mount.

``arm`` and ``hand`` are robot references ``"<package>:<id>"`` (:mod:`rwsdk.embodiments.package`), resolved to
their robot directories when the spec is read, so a spec naming a robot that is not installed fails here.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from rwsdk.conventions import HAND_SIDES
from rwsdk.embodiments.reference import resolve_reference
from rwsdk.embodiments.robot_dir import RobotHeader
from rwsdk.embodiments.toml_table import Table, req, req_strs
from rwsdk.errors import FileFormatError

MOUNTS = ("model-root",)


@dataclass(frozen=True)
class CompositeSpec:
    """An arm carrying one side of a hand on its flange.

    Attributes:
        arm_directory, hand_directory: the robot directories of the arm (kind ``arm``) and the hand (kind ``hand``).
        mount: where the palm sits on the flange; ``"model-root"``: the palm's pose in the hand model's root frame
            (hand models written to be attached at the flange, as robosuite's are).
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
    return CompositeSpec(
        **header.fields(),
        arm_directory=resolve_reference(req(top, "arm", str), top.path, "arm"),
        hand_directory=resolve_reference(req(top, "hand", str), top.path, "hand"),
        sides=sides,
        mount=mount,
    )
