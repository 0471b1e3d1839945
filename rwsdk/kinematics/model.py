"""RobotModel: one controlled kinematic chain of a real robot model file, in the caller's frame.

Pinocchio is the reference for FK and Jacobians; the compiled :class:`SerialChain` (for the fast
built-in IK) is built from the same model and checked against it at construction.
"""

from __future__ import annotations

import copy
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rwsdk.errors import KinematicsError, NonFiniteError, ShapeError
from rwsdk.kinematics.chain import SerialChain, chain_fk_numpy, compile_chain

if TYPE_CHECKING:
    from rwsdk.kinematics.collision import CollisionChecker


def _pose(value: Any, field: str) -> np.ndarray:
    from rwsdk.core.validation import check_finite, check_poses

    T = np.asarray(value, dtype=float)
    if T.shape != (4, 4):
        raise ShapeError(field, "(4, 4) pose", f"shape {T.shape}")
    check_finite(field, T)
    check_poses(field, T[None])
    return T.copy()


class RobotModel:
    """A robot's controlled joints, limits, TCP and base placement, with FK / Jacobian / self-collision.

    Build with :meth:`from_file`. ``q`` is always (n,) [rad or m] in ``joint_names`` order. A continuous
    (unbounded revolute) joint's coordinate is its angle [rad], any real value (not wrapped); its
    ``lower`` / ``upper`` are -inf / +inf and ``continuous`` marks it.
    """

    name: str
    joint_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    continuous: np.ndarray
    velocity_limit: np.ndarray
    source_path: str
    source_format: str
    urdf_xml: str | None
    package_dirs: tuple[str, ...]
    ee_frame: str
    tcp_offset: np.ndarray
    base_pose: np.ndarray
    locked_values: dict[str, float]
    pin_model: Any  # pinocchio.Model (pinocchio ships no type stubs)
    pin_data: Any  # pinocchio.Data
    tcp_frame_id: int
    backend_cache: dict[str, Any]
    collision_info: str
    _pin_index: np.ndarray
    _collision: CollisionChecker | None
    _build_args: dict[str, Any]

    @classmethod
    def from_file(
        cls,
        path: str | os.PathLike[str],
        *,
        ee_frame: str,
        joints: Sequence[str] | None = None,
        package_dirs: Sequence[str] = (),
        tcp_offset: np.ndarray | None = None,
        base_pose: np.ndarray | None = None,
        locked: Mapping[str, float] | None = None,
        name: str | None = None,
        velocity_limits: Mapping[str, float] | None = None,
    ) -> RobotModel:
        """Load URDF (.urdf; .xacro via the xacro package) or MJCF (.xml) with Pinocchio.

        Args:
            path: the model file.
            ee_frame: frame / body / link name the TCP is attached to.
            joints: controlled joints in the order of q (default: the 1-DoF joints on the chain from the
                root to ee_frame). Every other joint is locked (``pin.buildReducedModel``).
            package_dirs: extra directories resolving ``package://`` mesh URIs (the file's ancestors are
                always searched).
            tcp_offset: (4, 4) TCP in the ee_frame (default identity).
            base_pose: (4, 4) robot base in the caller's frame (default identity), applied to fk.
            locked: values [rad or m] of locked joints (default: neutral, clipped into limits).
            name: model name (default: the file stem).
            velocity_limits: [rad/s or m/s] per joint, overriding the file's (MJCF files have none).

        Raises:
            FileFormatError, FrameNotFoundError, JointNotFoundError, UnsupportedJointError, KinematicsError.
        """
        from rwsdk.kinematics.build import reduce_model
        from rwsdk.kinematics.loading import load_model

        tcp = np.eye(4) if tcp_offset is None else _pose(tcp_offset, "RobotModel.tcp_offset")
        base = np.eye(4) if base_pose is None else _pose(base_pose, "RobotModel.base_pose")
        loaded = load_model(path, tuple(str(d) for d in package_dirs))
        parts = reduce_model(loaded, ee_frame, joints, locked, tcp, velocity_limits, str(path))
        self = cls.__new__(cls)
        self._build_args = dict(path=str(path), ee_frame=ee_frame, joints=None if joints is None else tuple(joints),
                                package_dirs=tuple(str(d) for d in package_dirs), tcp_offset=tcp, base_pose=base,
                                locked=dict(locked or {}), name=name, velocity_limits=dict(velocity_limits or {}))  # fmt: skip
        self.name = name or Path(path).name.split(".")[0]
        self.source_path = str(Path(path).resolve())
        self.source_format = loaded.source_format
        self.urdf_xml = loaded.urdf_xml
        self.package_dirs = loaded.package_dirs
        self.ee_frame = ee_frame
        self.tcp_offset = tcp
        self.joint_names = parts.joint_names
        self.lower, self.upper, self.velocity_limit = parts.lower, parts.upper, parts.velocity_limit
        self.continuous = parts.continuous
        for a in (self.lower, self.upper, self.continuous, self.velocity_limit, self.tcp_offset):
            a.setflags(write=False)
        self.locked_values = dict(parts.locked_values)
        self.pin_model = parts.pin_model
        self.pin_data = parts.pin_model.createData()
        self.tcp_frame_id = parts.tcp_frame_id
        self.backend_cache = {}  # IK backends' expensive set-up (MuJoCo / placo models), filled lazily
        self._pin_index = parts.pin_index
        self._collision, self.collision_info = None, loaded.geometry_error or "no collision geometry"
        if parts.geometry is not None:
            from rwsdk.kinematics.collision import CollisionChecker, build_pairs

            kept, dropped = build_pairs(parts.pin_model, parts.geometry, self.to_pin(self.neutral()))
            self._collision = CollisionChecker(parts.pin_model, parts.geometry)
            self.collision_info = (
                f"{kept} link pairs checked (convex hulls, then meshes; {dropped} in contact at neutral dropped)"
            )
        self._set_base(base)
        return self

    # --- placement ---------------------------------------------------------------------------------

    def _set_base(self, base_pose: np.ndarray) -> None:
        self.base_pose = base_pose
        self.base_pose.setflags(write=False)
        self.chain: SerialChain = compile_chain(self.pin_model, self.tcp_frame_id, self._pin_index, base_pose)
        rng = np.random.default_rng(0)
        lo, hi = self.sampling_bounds()
        for _ in range(3):
            q = rng.uniform(lo, hi) + 2.0 * np.pi * rng.integers(-2, 3, self.nq) * self.continuous
            if np.abs(chain_fk_numpy(self.chain, q) - self.fk(q)).max() > 1e-9:
                raise KinematicsError(f"{self.name}: compiled chain disagrees with Pinocchio FK (unsupported joint layout)")

    def with_base(self, base_pose: np.ndarray) -> RobotModel:
        """A cheap copy placed at another base pose (4, 4) in the caller frame (shares the Pinocchio model)."""
        other = copy.copy(self)
        other.pin_data = self.pin_model.createData()
        other._set_base(_pose(base_pose, "RobotModel.base_pose"))
        return other

    # --- basic properties ----------------------------------------------------------------------------

    @property
    def nq(self) -> int:
        return len(self.joint_names)

    @property
    def has_collision_geometry(self) -> bool:
        """Capability flag: False when the file has no (loadable) collision geometry."""
        return self._collision is not None

    def sampling_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) (n,) each, finite: the limits, with one turn [-pi, pi] for continuous joints (for sampling
        configurations and IK restart seeds; a continuous joint itself is not bounded)."""
        lo, hi = np.array(self.lower, dtype=float), np.array(self.upper, dtype=float)
        lo[self.continuous], hi[self.continuous] = -np.pi, np.pi
        return lo, hi

    def neutral(self) -> np.ndarray:
        """(n,) the model's neutral configuration, replaced by the limit midpoint where it is outside limits."""
        import pinocchio as pin

        q = self.from_pin(pin.neutral(self.pin_model))
        outside = (q < self.lower) | (q > self.upper)
        q[outside] = 0.5 * (self.lower[outside] + self.upper[outside])
        return q

    def within_limits(self, q: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """(...,) bool: every joint of q (..., n) within [lower - tol, upper + tol]."""
        q = np.asarray(q, dtype=float)
        return np.all((q >= self.lower - tol) & (q <= self.upper + tol), axis=-1)

    def check_q(self, q: Any, field: str = "q") -> np.ndarray:
        """Validate one configuration: (n,) finite floats."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,):
            raise ShapeError(field, f"({self.nq},) joint vector for {self.name}", f"shape {q.shape}")
        if not np.all(np.isfinite(q)):
            raise NonFiniteError(field, "finite joint values", "NaN or inf")
        return q

    def to_pin(self, q: np.ndarray) -> np.ndarray:
        """(n,) caller order -> Pinocchio's q of the reduced model."""
        q_pin = np.empty(self.pin_model.nq)
        q_pin[self._pin_index] = q
        i = self._pin_index[self.continuous]
        if i.size:
            angle = np.asarray(q, dtype=float)[self.continuous]
            q_pin[i], q_pin[i + 1] = np.cos(angle), np.sin(angle)
        return q_pin

    def from_pin(self, q_pin: np.ndarray) -> np.ndarray:
        """Pinocchio's q of the reduced model -> (n,) caller order (continuous joints: atan2(sin, cos) in (-pi, pi])."""
        q_pin = np.asarray(q_pin, dtype=float)
        q = q_pin[self._pin_index].copy()
        i = self._pin_index[self.continuous]
        if i.size:
            q[self.continuous] = np.arctan2(q_pin[i + 1], q_pin[i])
        return q

    # --- kinematics ----------------------------------------------------------------------------------

    def fk(self, q: Any) -> np.ndarray:
        """(4, 4) TCP pose in the caller frame: base_pose @ T_root_ee(q) @ tcp_offset."""
        import pinocchio as pin

        q = self.check_q(q)
        pin.forwardKinematics(self.pin_model, self.pin_data, self.to_pin(q))
        M = pin.updateFramePlacement(self.pin_model, self.pin_data, self.tcp_frame_id)
        return self.base_pose @ M.homogeneous

    def fk_batch(self, Q: Any) -> np.ndarray:
        """(T, 4, 4) TCP poses for configurations Q (T, n)."""
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.nq:
            raise ShapeError("Q", f"(T, {self.nq}) joint trajectory", f"shape {Q.shape}")
        return np.stack([self.fk(q) for q in Q]) if len(Q) else np.zeros((0, 4, 4))

    def jacobian(self, q: Any) -> np.ndarray:
        """(6, n) TCP Jacobian [linear; angular], axes of the caller frame, reference point at the TCP."""
        import pinocchio as pin

        q = self.check_q(q)
        J = pin.computeFrameJacobian(self.pin_model, self.pin_data, self.to_pin(q), self.tcp_frame_id, pin.LOCAL_WORLD_ALIGNED)
        J = np.asarray(J)[:, [self.pin_model.joints[self.pin_model.getJointId(n)].idx_v for n in self.joint_names]]
        R = self.base_pose[:3, :3]
        return np.vstack([R @ J[:3], R @ J[3:]])

    # --- the FrameKinematics protocol (rwsdk.conformance.frames): one oriented frame, the TCP ---------------

    oriented = True
    """The protocol's frames have orientations (``frame_rotations``, ``frame_angular_jacobians``)."""

    @property
    def frame_names(self) -> tuple[str, ...]:
        """The protocol's frames: the TCP (``ee_frame``)."""
        return (self.ee_frame,)

    def frame_positions(self, q: Any) -> np.ndarray:
        """(1, 3) [m] TCP position, caller frame (``fk(q)[:3, 3]``)."""
        return self.fk(q)[None, :3, 3]

    def frame_rotations(self, q: Any) -> np.ndarray:
        """(1, 3, 3) TCP rotation, caller frame."""
        return self.fk(q)[None, :3, :3]

    def frame_jacobians(self, q: Any) -> np.ndarray:
        """(1, 3, n) [m/rad] TCP linear Jacobian (``jacobian(q)[:3]``)."""
        return self.jacobian(q)[None, :3]

    def frame_angular_jacobians(self, q: Any) -> np.ndarray:
        """(1, 3, n) [rad/rad] TCP angular Jacobian, world axes (``jacobian(q)[3:]``)."""
        return self.jacobian(q)[None, 3:]

    def self_collision(self, q: Any) -> bool:
        """True when two non-adjacent links' collision meshes intersect at q (False without collision geometry:
        see :attr:`has_collision_geometry`). Pairs in contact at the neutral pose are never checked."""
        q = self.check_q(q)
        return False if self._collision is None else self._collision.in_collision(self.to_pin(q))

    def colliding_pairs(self, q: Any) -> list[tuple[str, str]]:
        """Names of the geometry pairs in collision at q (empty without collision geometry)."""
        q = self.check_q(q)
        return [] if self._collision is None else self._collision.colliding_pairs(self.to_pin(q))

    def ee_target_in_root(self, tcp_target: np.ndarray) -> np.ndarray:
        """(4, 4) pose of ee_frame in the model root frame that puts the TCP at ``tcp_target`` (caller frame)."""
        from rwsdk.conventions import invert_pose

        return invert_pose(self.base_pose) @ tcp_target @ invert_pose(self.tcp_offset)

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        """Pickle as the file and arguments it was built from (Pinocchio / coal objects are rebuilt), so models
        travel to worker processes; the current base placement is kept."""
        return (_rebuild, (self._build_args, np.array(self.base_pose)))

    def __repr__(self) -> str:
        return f"RobotModel({self.name!r}, {self.source_format}, nq={self.nq}, ee={self.ee_frame!r})"


def _rebuild(args: dict[str, Any], base_pose: np.ndarray) -> RobotModel:
    model = RobotModel.from_file(**args)
    return model if np.array_equal(model.base_pose, base_pose) else model.with_base(base_pose)
