"""The ``frame_kinematics`` conformance adapter of a hand (:class:`rwsdk.conformance.frames.FrameRetargeting`).

Thin: the frames are the spec's points (fingertips and intermediate points, ``<finger>:<keypoint>``), their
positions and Jacobians come from the solver's own numba kernels (:mod:`rwsdk.embodiments.hand.kernels`) in the palm
frame, and the round trip goes through :meth:`HandEmbodiment.retarget` (a HandTrack in a demo).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.conformance.frames import check_joint_vector

if TYPE_CHECKING:
    from rwsdk.core.trajectory import RobotTrajectory
    from rwsdk.embodiments.hand.embodiment import HandEmbodiment

ROUNDTRIP_TOL = {"mean": 0.001, "max": 0.005}
"""[m] fingertip error of FK -> retarget -> FK. With fingertip positions as the only objective a reachable target
is an exact optimum; Levenberg-Marquardt stopping at a joint limit leaves a few mm on a few configurations
(measured over 8 seeds x 24 configurations: mean <= 0.05 mm, worst tip 3.0 mm on Inspire, 1.7 mm Allegro /
Ability, 1e-8 m Shadow). The same 5 mm bound as ``tests/test_hands_roundtrip.py``."""

RETARGET_OPTIONS = {
    "objective": "position", "max_iter": 200, "restart_error": 0.002, "temporal_weight": 0.0,
    "posture_weight": 0.0, "penetration": False,
}  # fmt: skip
"""The retargeting of the round trip: fingertip positions as the only objective (independent random frames, so no
temporal or posture pull; penetration terms off since random configurations may touch)."""


class HandFrameKinematics:
    """The spec points of ``emb`` as named frames; q = the independent joints (the trajectory columns)."""

    roundtrip_tol = ROUNDTRIP_TOL

    def __init__(self, emb: HandEmbodiment):
        self.emb = emb
        self.k = emb.kinematics
        sd = emb.side_spec
        self.joint_names = tuple(self.k.names)
        self.frame_names = tuple(f"{p.finger}:{p.keypoint}" for p in sd.points)
        self.roundtrip_frames = tuple(self.frame_names[i] for i in emb.tip_indices)
        self.lower, self.upper = emb.joint_limits()

    def neutral(self) -> NDArray[np.float64]:
        """(n,) the open hand (:meth:`HandEmbodiment.rest_pose`)."""
        return self.emb.rest_pose()

    def _q(self, q: Any) -> NDArray[np.float64]:
        return check_joint_vector(q, len(self.joint_names), self.emb.name)

    def frame_positions(self, q: Any) -> NDArray[np.float64]:
        """(P, 3) [m] spec points in the palm frame at q (n,)."""
        from rwsdk.embodiments.hand.kernels import points_only

        k = self.k
        return points_only(self._q(q), k.A, k.b, k.parents, k.placements, k.axes, k.point_joint, k.point_local)

    def frame_jacobians(self, q: Any) -> NDArray[np.float64]:
        """(P, 3, n) point Jacobians [m/rad] (mimic joints chained through ``A``)."""
        from rwsdk.embodiments.hand.kernels import points_and_jacobians

        k = self.k
        q = self._q(q)
        return points_and_jacobians(q, k.A, k.b, k.parents, k.placements, k.axes, k.ancestors, k.point_joint, k.point_local)[1]

    def sample_configurations(self, rng: np.random.Generator, n: int) -> NDArray[np.float64]:
        """(n, n_joints) uniform over the whole joint box (independent frames)."""
        return rng.uniform(self.lower, self.upper, size=(n, len(self.lower)))

    def human_keypoints(self, positions: NDArray[np.float64]) -> NDArray[np.float64]:
        """Wrist-frame human keypoints (T, 21, 3) [m] whose scaled, mapped points are ``positions`` (T, P, 3) [m] (palm).

        Keypoints 0, 5 and 9 are placed so that the wrist frame estimated from them is the identity (index MCP on
        the thumb side: +y for a right hand, -y for a left one); the spec points' keypoints carry the targets.
        """
        sd, s = self.emb.side_spec, self.emb.spec.scaling
        R, W = sd.wrist[:3, :3], sd.wrist[:3, 3]
        local = np.zeros((len(positions), 21, 3))
        local[:, 9] = [0.0, 0.0, 0.09]
        local[:, 5] = [0.0, 0.02 if self.emb.side == "right" else -0.02, 0.085]
        for i, p in enumerate(sd.points):
            local[:, p.keypoint] = np.einsum("ji,tj->ti", R, positions[:, i] - W) / s
        return local

    def retarget_frames(self, positions: NDArray[np.float64], rotations: None = None, sequence: bool = False) -> RobotTrajectory:
        """The hand's retargeting (:data:`RETARGET_OPTIONS`) of a demo whose keypoints map onto ``positions`` (T, P, 3)."""
        from rwsdk.core.demo import HOIDemo
        from rwsdk.core.hand import HandTrack

        local = self.human_keypoints(np.asarray(positions, float))
        ts = np.arange(len(local)) / 30.0
        demo = HOIDemo(timestamps=ts, hands=(HandTrack(self.emb.side, ts, local),), frame="world")
        return self.emb.retarget(demo, hand=self.emb.side, **RETARGET_OPTIONS)

    def trajectory_frame_positions(self, trajectory: RobotTrajectory) -> NDArray[np.float64]:
        """(T, P, 3) [m] spec points of a trajectory's q, palm frame."""
        idx = [list(trajectory.joint_names).index(j) for j in self.joint_names]
        return np.stack([self.frame_positions(q) for q in np.asarray(trajectory.q)[:, idx]])
