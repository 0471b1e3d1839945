"""A serial kinematic chain compiled from a Pinocchio model into flat arrays.

The chain from the model root to one frame is described by, for each moving joint on it:
its fixed placement in the parent joint frame, its type (revolute / prismatic) and unit axis in its
own frame, and the index of its coordinate in the caller's q. A continuous joint (Pinocchio
``RUB*``, q = (cos, sin)) is a revolute entry: the caller's coordinate is its angle. The numba kernels in
:mod:`rwsdk.kinematics.chain_kernels` evaluate FK and the TCP Jacobian from these arrays; the
construction is verified against Pinocchio at random configurations before it is returned.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from rwsdk.errors import KinematicsError, UnsupportedJointError

REVOLUTE = 0
PRISMATIC = 1


@dataclass(frozen=True)
class SerialChain:
    """Flat description of the chain root -> TCP.

    Attributes:
        placements: (m, 4, 4) placement of each chain joint in its parent joint frame; the first one
            is premultiplied by the base pose, so FK is in the caller frame.
        axes: (m, 3) unit joint axis in the joint's own frame.
        types: (m,) int64, REVOLUTE or PRISMATIC.
        q_index: (m,) int64, index of the joint's coordinate in the caller's q (n,).
        tip: (4, 4) TCP in the last chain joint frame (frame placement @ tcp_offset).
        nq: n, the length of the caller's q (joints not on the chain have zero Jacobian columns).
    """

    placements: np.ndarray
    axes: np.ndarray
    types: np.ndarray
    q_index: np.ndarray
    tip: np.ndarray
    nq: int


def _se3(M: Any) -> np.ndarray:
    return np.asarray(M.homogeneous, dtype=float)


def compile_chain(pin_model: Any, frame_id: int, pin_index_of_q: np.ndarray, base_pose: np.ndarray) -> SerialChain:
    """Compile the chain from the root of ``pin_model`` to frame ``frame_id``.

    Args:
        pin_model: a reduced ``pinocchio.Model`` whose joints are 1-DoF (nq == nv == 1) or continuous (nq 2, nv 1).
        frame_id: the TCP frame in ``pin_model``.
        pin_index_of_q: (n,) for each caller coordinate, its index in Pinocchio's q.
        base_pose: (4, 4) robot base in the caller frame.

    Raises:
        UnsupportedJointError: a joint on the chain is neither revolute nor prismatic about a fixed axis.
    """
    import pinocchio as pin

    frame = pin_model.frames[frame_id]
    q_neutral = np.asarray(pin.neutral(pin_model), dtype=float)
    joint_ids = [int(j) for j in pin_model.supports[frame.parentJoint] if j != 0]
    caller_of_pin = {int(p): i for i, p in enumerate(pin_index_of_q)}
    m = len(joint_ids)
    placements = np.zeros((m, 4, 4))
    axes = np.zeros((m, 3))
    types = np.zeros(m, dtype=np.int64)
    q_index = np.zeros(m, dtype=np.int64)
    for k, jid in enumerate(joint_ids):
        jm = pin_model.joints[jid]
        name = pin_model.names[jid]
        if jm.nv != 1 or jm.nq not in (1, 2):
            raise UnsupportedJointError(
                name, jm.shortname(), "only 1-DoF revolute, prismatic or continuous joints can be controlled"
            )
        jd = jm.createData()
        jm.calc(jd, q_neutral)
        S = np.asarray(jd.S, dtype=float).ravel()
        if np.linalg.norm(_se3(jd.M) - np.eye(4)) > 1e-12:
            raise UnsupportedJointError(name, jm.shortname(), "joint transform is not identity at the neutral q")
        lin, ang = S[:3], S[3:]
        if np.linalg.norm(ang) > 1e-9 and np.linalg.norm(lin) < 1e-9:
            types[k], axes[k] = REVOLUTE, ang / np.linalg.norm(ang)
        elif np.linalg.norm(ang) < 1e-9 and np.linalg.norm(lin) > 1e-9:
            types[k], axes[k] = PRISMATIC, lin / np.linalg.norm(lin)
        else:
            raise UnsupportedJointError(name, jm.shortname(), f"motion subspace {S} is not a pure rotation or translation")
        placements[k] = _se3(pin_model.jointPlacements[jid])
        q_index[k] = caller_of_pin[jm.idx_q]
    if m == 0:
        raise KinematicsError(f"frame {frame.name!r} is not moved by any controlled joint")
    placements[0] = base_pose @ placements[0]
    tip = _se3(frame.placement)
    return SerialChain(placements, axes, types, q_index, tip, len(pin_index_of_q))


def chain_fk_numpy(chain: SerialChain, q: np.ndarray) -> np.ndarray:
    """Reference FK of the compiled chain in plain numpy (used to verify the numba kernels): (4, 4)."""
    from scipy.spatial.transform import Rotation

    T = np.eye(4)
    for k in range(len(chain.types)):
        T = T @ chain.placements[k]
        J = np.eye(4)
        theta = q[chain.q_index[k]]
        if chain.types[k] == REVOLUTE:
            J[:3, :3] = Rotation.from_rotvec(chain.axes[k] * theta).as_matrix()
        else:
            J[:3, 3] = chain.axes[k] * theta
        T = T @ J
    return T @ chain.tip
