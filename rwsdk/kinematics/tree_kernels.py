"""numba kernels: forward kinematics of a tree of 1-DoF revolute joints, shared by the hand and humanoid solvers."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def joint_frames(q_full, parents, placements, axes):
    """Joint rotations (J, 3, 3) and origins (J, 3) [m] in the tree's root frame at ``q_full`` (J,) [rad].

    ``parents`` (J,): parent joint, -1 for joints on the root; ``placements`` (J, 4, 4): each joint's placement in
    its parent joint's frame (the root frame for -1) at q = 0; ``axes`` (J, 3): unit rotation axes in the joint frame.
    Joints in topological order (a parent before its children), 1-DoF revolute.
    """
    J = q_full.shape[0]
    R = np.empty((J, 3, 3))
    p = np.empty((J, 3))
    B = np.empty((3, 3))
    for j in range(J):
        par = parents[j]
        for r in range(3):  # B = R_parent @ placement rotation, p_j = R_parent @ t + p_parent
            if par < 0:
                for c in range(3):
                    B[r, c] = placements[j, r, c]
                p[j, r] = placements[j, r, 3]
            else:
                acc = p[par, r]
                for c in range(3):
                    B[r, c] = (
                        R[par, r, 0] * placements[j, 0, c]
                        + R[par, r, 1] * placements[j, 1, c]
                        + R[par, r, 2] * placements[j, 2, c]
                    )
                    acc += R[par, r, c] * placements[j, c, 3]
                p[j, r] = acc
        x, y, z = axes[j, 0], axes[j, 1], axes[j, 2]
        ca, sa = np.cos(q_full[j]), np.sin(q_full[j])
        C = 1.0 - ca
        m00, m01, m02 = ca + x * x * C, x * y * C - z * sa, x * z * C + y * sa
        m10, m11, m12 = y * x * C + z * sa, ca + y * y * C, y * z * C - x * sa
        m20, m21, m22 = z * x * C - y * sa, z * y * C + x * sa, ca + z * z * C
        for r in range(3):
            b0, b1, b2 = B[r, 0], B[r, 1], B[r, 2]
            R[j, r, 0] = b0 * m00 + b1 * m10 + b2 * m20
            R[j, r, 1] = b0 * m01 + b1 * m11 + b2 * m21
            R[j, r, 2] = b0 * m02 + b1 * m12 + b2 * m22
    return R, p
