"""The humanoid's Pinocchio model: free-flyer root, body-map points and sole corners as extra frames.

Configuration ``q`` (nq,) = [base xyz [m], base quaternion (x, y, z, w) (Pinocchio's order), actuated
joints (dof,)]; velocity / tangent (nv,) = [base linear, base angular (base frame), joints].
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.humanoid.spec import HumanoidSpec
from rwsdk.errors import FileFormatError


@dataclass
class HumanoidModel:
    """A loaded humanoid.

    Attributes:
        model, data: Pinocchio model (free-flyer root) and its data.
        joints: the dof actuated joint names, in q order after the 7 base coordinates.
        lower, upper: (dof,) position limits [rad or m]; velocity: (dof,) [rad/s].
        q_home: (nq,) standing posture with the base at the origin.
        point_ids: frame id per body-map entry, in ``spec.body_map`` order.
        corner_ids: (2, C) frame ids of the sole corners (left, right).
        foot_ids: (2,) frame ids of the feet; base_id / torso_id: base and torso frames.
        hand_ids: (2,) frame ids of the left and right hand contact points (``spec.hand_point``), hand_radius: (2,) [m].
    """

    model: Any
    data: Any
    joints: tuple[str, ...]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    velocity: NDArray[np.float64]
    q_home: NDArray[np.float64]
    point_ids: tuple[int, ...]
    corner_ids: NDArray[np.int64]
    foot_ids: tuple[int, int]
    base_id: int
    torso_id: int
    hand_ids: tuple[int, ...] = ()
    hand_radius: tuple[float, ...] = ()

    @property
    def dof(self) -> int:
        return len(self.joints)


def _frame(model: Any, name: str, path: Path) -> int:
    if not model.existFrame(name):
        raise FileFormatError(path, f"frame {name!r} named in the spec is not in the model {model.name!r}")
    return int(model.getFrameId(name))


def _add_point(pin: Any, model: Any, parent_frame: int, name: str, offset: NDArray[np.float64]) -> int:
    f = model.frames[parent_frame]
    placement = f.placement * pin.SE3(np.eye(3), np.asarray(offset, float))
    return int(model.addFrame(pin.Frame(name, f.parentJoint, parent_frame, placement, pin.FrameType.OP_FRAME)))


def build_model(spec: HumanoidSpec, path: Path, package_dirs: tuple[str, ...]) -> HumanoidModel:
    """Load the model file of ``spec`` with a free-flyer root and add the spec's points as frames.

    Raises:
        FileFormatError: a frame or joint named in the spec is missing, or the dof does not match.
    """
    import pinocchio as pin

    if spec.model.format == "urdf":
        model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    else:
        model = pin.buildModelFromMJCF(str(path), pin.JointModelFreeFlyer())
    joints = tuple(model.names[i] for i in range(2, model.njoints))
    if model.nq - 7 != len(joints) or model.nv - 6 != len(joints):
        raise FileFormatError(path, "every actuated joint must have one coordinate (no continuous / spherical joints)")
    if len(joints) != spec.dof:
        raise FileFormatError(spec.spec_path, f"dof = {spec.dof} but the model has {len(joints)} actuated joints")
    point_ids = tuple(
        _add_point(pin, model, _frame(model, p.link, spec.spec_path), f"rwsdk_{p.human}", p.offset) for p in spec.body_map
    )
    corners = []
    for foot in spec.feet:
        fid = _frame(model, foot.frame, spec.spec_path)
        corners.append([_add_point(pin, model, fid, f"rwsdk_{foot.side}_corner{i}", c) for i, c in enumerate(foot.corners)])
    foot_ids = (_frame(model, spec.feet[0].frame, spec.spec_path), _frame(model, spec.feet[1].frame, spec.spec_path))
    hands = [spec.hand_point(s) for s in ("left", "right")]
    hand_ids = tuple(
        _add_point(pin, model, _frame(model, h.link, spec.spec_path), f"rwsdk_{h.side}_hand", h.offset) for h in hands
    )
    q_home = pin.neutral(model)
    for name, value in spec.home.items():
        if not model.existJointName(name):
            raise FileFormatError(spec.spec_path, f"[kinematics].home names {name!r}, not a joint of the model")
        q_home[model.joints[model.getJointId(name)].idx_q] = value
    base_id = _frame(model, spec.base_frame, spec.spec_path)
    if model.frames[base_id].parentJoint != 1:
        raise FileFormatError(
            spec.spec_path, f"[kinematics].base_frame {spec.base_frame!r} must be rigidly attached to the root body"
        )
    lower, upper = model.lowerPositionLimit[7:].copy(), model.upperPositionLimit[7:].copy()
    velocity = model.velocityLimit[6:].copy()
    velocity[~np.isfinite(velocity) | (velocity <= 0)] = 20.0  # a joint without a declared velocity limit
    q_home[7:] = np.clip(q_home[7:], lower, upper)
    return HumanoidModel(
        model=model,
        data=model.createData(),
        joints=joints,
        lower=lower,
        upper=upper,
        velocity=velocity,
        q_home=q_home,
        point_ids=point_ids,
        corner_ids=np.array(corners, dtype=np.int64),
        foot_ids=foot_ids,
        base_id=base_id,
        torso_id=_frame(model, spec.torso_frame, spec.spec_path),
        hand_ids=hand_ids,
        hand_radius=tuple(h.radius for h in hands),
    )


def frame_positions(hm: HumanoidModel, q: NDArray[np.float64], ids: NDArray[np.int64] | tuple[int, ...]) -> NDArray[np.float64]:
    """(len(ids), 3) [m] world positions of frames ``ids`` at configuration ``q`` (nq,)."""
    import pinocchio as pin

    pin.framesForwardKinematics(hm.model, hm.data, q)
    return np.array([hm.data.oMf[int(i)].translation for i in np.ravel(ids)])


def base_offset(hm: HumanoidModel) -> NDArray[np.float64]:
    """(4, 4) fixed pose of the base frame in the free-flyer root (identity when the root body is the base)."""
    return np.asarray(hm.model.frames[hm.base_id].placement.homogeneous)


def base_columns(hm: HumanoidModel, qs: NDArray[np.float64]) -> NDArray[np.float64]:
    """(T, 7) base-frame poses [x, y, z, qw, qx, qy, qz] of configurations (T, nq), canonical frame."""
    from scipy.spatial.transform import Rotation

    root = np.tile(np.eye(4), (len(qs), 1, 1))
    root[:, :3, :3] = Rotation.from_quat(qs[:, 3:7]).as_matrix()
    root[:, :3, 3] = qs[:, :3]
    base = root @ base_offset(hm)
    quat = Rotation.from_matrix(base[:, :3, :3]).as_quat(scalar_first=True)
    quat *= np.where(quat[:, :1] < 0, -1.0, 1.0)  # w >= 0: one of the two equivalent signs, chosen
    return np.hstack([base[:, :3, 3], quat])


def configurations(hm: HumanoidModel, q_columns: NDArray[np.float64]) -> NDArray[np.float64]:
    """(T, nq) Pinocchio configurations from a trajectory's q (T, dof + 7): joints then the base-frame pose."""
    from scipy.spatial.transform import Rotation

    cols = np.asarray(q_columns, float)
    base = np.tile(np.eye(4), (len(cols), 1, 1))
    base[:, :3, :3] = Rotation.from_quat(cols[:, -4:], scalar_first=True).as_matrix()
    base[:, :3, 3] = cols[:, -7:-4]
    root = base @ np.linalg.inv(base_offset(hm))
    quat = Rotation.from_matrix(root[:, :3, :3]).as_quat()  # (x, y, z, w): Pinocchio's order
    return np.hstack([root[:, :3, 3], quat, cols[:, : hm.dof]])
