"""The declarative robot spec (``robots/<id>/spec.toml``) and its validation.

A robot directory holds ``spec.toml``, ``README.md`` and ``LICENSE``; the model file itself stays in
the wheel that ships it (``[model] wheel`` + ``path`` inside that wheel's install tree). Everything
here is data: adding a robot means adding a directory, not code.

Every problem raises :class:`rwsdk.errors.FileFormatError` naming the spec file and the key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.arm.gripper import GripperSpec, parse_gripper
from rwsdk.embodiments.model_source import ModelSource, parse_model_source, read_toml
from rwsdk.embodiments.toml_table import Table, pose_from, req, req_floats, req_strs
from rwsdk.errors import FileFormatError

REQUIRED_FILES = ("spec.toml", "README.md", "LICENSE")


@dataclass(frozen=True)
class BasePlacement:
    """Robot base pose in the canonical frame A (z up, origin at the object, +y = approach).

    Attributes:
        pose: (4, 4) T_A_base.
        table_z: [m] height of the table surface in A (the object sits on it, origin above it).
        reach_box: [m] edge of the cube around the origin the TCP reaches with a downward approach.
    """

    pose: NDArray[np.float64]
    table_z: float
    reach_box: float


@dataclass(frozen=True)
class ArmSpec:
    """One arm + parallel gripper, as declared in its ``spec.toml``.

    Attributes:
        directory: the robot directory.
        id: entry-point name, equal to the directory name.
        joints: the n controlled arm joints, in order (n == dof).
        home: (n,) [rad] neutral / home posture, also the IK posture reference.
        velocity_limit: (n,) [rad/s] or None to keep the model file's limits.
        tcp: (4, 4) TCP pose in ``ee_frame``; TCP z = approach axis, TCP y = finger closing axis.
        retarget: weights and tolerances passed to the IK options.
        continuous_joints: joints without end stops (the model file gives no range).
    """

    directory: Path
    id: str
    kind: str
    name: str
    maker: str
    dof: int
    licence: str
    tags: tuple[str, ...]
    model: ModelSource
    ee_frame: str
    joints: tuple[str, ...]
    home: NDArray[np.float64]
    velocity_limit: NDArray[np.float64] | None
    tcp: NDArray[np.float64]
    gripper: GripperSpec
    base: BasePlacement
    retarget: dict[str, float]
    continuous_joints: tuple[str, ...] = ()

    @property
    def spec_path(self) -> Path:
        return self.directory / "spec.toml"


def _retarget(t: Table) -> dict[str, float]:
    out: dict[str, float] = {}
    for key, value in t.data.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
            raise FileFormatError(t.path, f"[retarget].{key} must be a finite number >= 0, got {value!r}")
        out[key] = float(value)
    return out


def load_spec(directory: Path) -> ArmSpec:
    """Read and validate ``directory/spec.toml``.

    Raises:
        FileFormatError: a required file or key is missing, or a value has the wrong type/shape.
    """
    directory = Path(directory)
    for name in REQUIRED_FILES:
        if not (directory / name).is_file():
            raise FileFormatError(directory / name, "required file of a robot directory is missing")
    path = directory / "spec.toml"
    top = Table(read_toml(path), path, "")
    rid = req(top, "id", str)
    if rid != directory.name:
        raise FileFormatError(path, f"id {rid!r} must equal the directory name {directory.name!r}")
    kind = req(top, "kind", str)
    if kind != "arm":
        raise FileFormatError(path, f"kind must be 'arm' for rwsdk-arms robots, got {kind!r}")
    dof = req(top, "dof", int)
    kin = top.sub("kinematics")
    joints = tuple(req_strs(kin, "joints"))
    if len(joints) != dof or len(set(joints)) != dof:
        raise FileFormatError(path, f"[kinematics].joints must list {dof} distinct joints (dof), got {list(joints)}")
    home = np.array(req_floats(kin, "home", dof))
    vel = np.array(req_floats(kin, "velocity_limit", dof)) if "velocity_limit" in kin.data else None
    if vel is not None and (vel <= 0).any():
        raise FileFormatError(path, f"[kinematics].velocity_limit must be > 0, got {vel.tolist()}")
    continuous = tuple(req_strs(kin, "continuous_joints")) if "continuous_joints" in kin.data else ()
    if not set(continuous) <= set(joints):
        raise FileFormatError(path, f"[kinematics].continuous_joints {list(continuous)} must be arm joints {list(joints)}")
    base_t = top.sub("base")
    gripper = parse_gripper(top.sub("gripper"))
    overlap = set(gripper.joints) & set(joints)
    if overlap:
        raise FileFormatError(path, f"[gripper].joints {sorted(overlap)} are also arm joints")
    return ArmSpec(
        directory=directory,
        id=rid,
        kind=kind,
        name=req(top, "name", str),
        maker=req(top, "maker", str),
        dof=dof,
        licence=req(top, "licence", str),
        tags=tuple(req_strs(top, "tags")),
        model=parse_model_source(top.sub("model")),
        ee_frame=req(kin, "ee_frame", str),
        joints=joints,
        home=home,
        velocity_limit=vel,
        tcp=pose_from(top.sub("tcp")),
        gripper=gripper,
        base=BasePlacement(pose_from(base_t), req(base_t, "table_z", float), req(base_t, "reach_box", float)),
        continuous_joints=continuous,
        retarget=_retarget(top.sub("retarget")),
    )
