"""The declarative robot spec (``robots/<id>/spec.toml``) and its validation.

A robot directory holds ``spec.toml``, ``README.md`` and ``LICENSE``; the model file itself stays in
the wheel that ships it (``[model] wheel`` + ``path`` inside that wheel's install tree). Everything
here is data: adding a robot means adding a directory, not code.

Every problem raises :class:`rwsdk.errors.FileFormatError` naming the spec file and the key.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.arm.gripper import GripperSpec, parse_gripper
from rwsdk.embodiments.arm.settings import GraspDefaults, SimSettings, parse_grasp, parse_sim
from rwsdk.embodiments.model_source import ModelSource, parse_model_source
from rwsdk.embodiments.robot_dir import RobotHeader, retarget_weights
from rwsdk.embodiments.toml_table import Table, pose_from, req, req_floats, req_strs
from rwsdk.errors import FileFormatError

ORIENTATION_TASKS = ("full", "pan_plane")
PLACEMENTS = ("fixed", "around_object")


@dataclass(frozen=True)
class BasePlacement:
    """Robot base pose in the canonical frame A (z up, origin at the object, +y = approach).

    Attributes:
        pose: (4, 4) T_A_base.
        table_z: [m] height of the table surface in A (the object sits on it, origin above it).
        reach_box: [m] edge of the cube around the origin the TCP reaches with a downward approach.
        placement: ``"fixed"`` (the base stands at ``pose`` for every demo) or ``"around_object"`` (``pose`` is
            nominal; each demo turns it about the canonical z axis, see :mod:`rwsdk.embodiments.arm.placement`).
        keep_out: [m] horizontal radius around the base origin the TCP (with the object) must stay out of when
            the placement is chosen (the base's footprint plus half an object); 0 = no constraint.
    """

    pose: NDArray[np.float64]
    table_z: float
    reach_box: float
    placement: str = "fixed"
    keep_out: float = 0.0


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
        orientation: ``"full"`` (6-D TCP pose task) or ``"pan_plane"`` (5-DoF pan + flex + roll arms: the
            targets' orientations are first projected onto the ones the arm can realise, see
            :mod:`rwsdk.embodiments.arm.pan_plane`).
        sim: how a simulator should model the arm where its defaults do not suit it (``[sim]``, optional).
        grasp: default options of the grasp estimator for this arm (``[grasp]``, optional).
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
    orientation: str = "full"
    sim: SimSettings = field(default_factory=SimSettings)
    grasp: GraspDefaults = field(default_factory=GraspDefaults)

    @property
    def spec_path(self) -> Path:
        return self.directory / "spec.toml"


def from_tables(top: Table, header: RobotHeader) -> ArmSpec:
    """The arm tables of a spec whose shared keys are ``header`` (called by :func:`rwsdk.embodiments.spec.load_spec`).

    Raises:
        FileFormatError: a required key is missing, or a value has the wrong type/shape.
    """
    path = top.path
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
    orientation = kin.data.get("orientation", "full")
    if orientation not in ORIENTATION_TASKS:
        raise FileFormatError(path, f"[kinematics].orientation must be one of {list(ORIENTATION_TASKS)}, got {orientation!r}")
    base_t = top.sub("base")
    placement = base_t.data.get("placement", "fixed")
    if placement not in PLACEMENTS:
        raise FileFormatError(path, f"[base].placement must be one of {list(PLACEMENTS)}, got {placement!r}")
    keep_out = req(base_t, "keep_out", float) if "keep_out" in base_t.data else 0.0
    if not 0.0 <= keep_out < 1.0:
        raise FileFormatError(path, f"[base].keep_out must be in [0, 1) m, got {keep_out}")
    gripper = parse_gripper(top.sub("gripper"))
    overlap = set(gripper.joints) & set(joints)
    if overlap:
        raise FileFormatError(path, f"[gripper].joints {sorted(overlap)} are also arm joints")
    return ArmSpec(
        **header.fields(),
        kind=header.kind,
        dof=dof,
        model=parse_model_source(top.sub("model")),
        ee_frame=req(kin, "ee_frame", str),
        joints=joints,
        home=home,
        velocity_limit=vel,
        tcp=pose_from(top.sub("tcp")),
        gripper=gripper,
        base=BasePlacement(
            pose_from(base_t), req(base_t, "table_z", float), req(base_t, "reach_box", float), placement, keep_out
        ),
        continuous_joints=continuous,
        orientation=orientation,
        retarget=retarget_weights(top.sub("retarget")),
        sim=parse_sim(top.sub("sim") if "sim" in top.data else None),
        grasp=parse_grasp(top.sub("grasp") if "grasp" in top.data else None),
    )
