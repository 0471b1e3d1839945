"""The ``frame_kinematics`` conformance adapter of a humanoid (:class:`rwsdk.conformance.frames.FrameRetargeting`).

Thin: the frames are the spec's body-map points (the frames :func:`rwsdk.embodiments.humanoid.model.build_model` adds,
named by their human keypoint), q = the actuated joints with the floating base held at the home pose with
the soles on z = 0 (canonical frame). Positions and Jacobians come from the embodiment's Pinocchio model;
the round trip goes through :meth:`HumanoidEmbodiment.retarget_keypoints` (scaling, foot contacts and
the whole-body IK included) and back through :func:`rwsdk.embodiments.humanoid.model.configurations`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.conformance.frames import check_joint_vector

if TYPE_CHECKING:
    from rwsdk.core.trajectory import RobotTrajectory
    from rwsdk.embodiments.humanoid.embodiment import HumanoidEmbodiment

ROUNDTRIP_TOL = {"mean": 0.02, "max": 0.05}
"""[m] body-point error of FK -> retarget -> FK. The retargeting is not an exact IK: it rescales limbs from the
keypoints, weighs pelvis / torso orientation, posture and smoothness, and locks the feet flat on the floor,
so weighted points are followed to about a centimetre (measured over 6 seeds x 24 frames: mean 4.5-6.5 mm
G1 / H1, 13-15 mm Talos; worst point 7 mm H1, 15 mm G1, 30 mm Talos). ``tests/test_humanoid_roundtrip.py``
uses 2 cm mean / 8 cm max."""

FPS = 30.0
UPPER_BODY = ("shoulder", "elbow", "arm", "waist", "torso")
"""Joint name parts of the joints the sampled motion moves (legs stay at home: the feet are the contacts)."""


class HumanoidFrameKinematics:
    """The body-map points of ``emb`` as named frames; q = the ``dof`` actuated joints (the first trajectory columns)."""

    roundtrip_tol = ROUNDTRIP_TOL

    def __init__(self, emb: HumanoidEmbodiment):
        from rwsdk.embodiments.humanoid.model import frame_positions

        self.emb = emb
        self.hm = hm = emb.model
        self.data = hm.model.createData()
        self.joint_names = tuple(hm.joints)
        self.frame_names = tuple(p.human for p in emb.spec.body_map)
        self.roundtrip_frames = tuple(p.human for p in emb.spec.body_map if p.weight > 0)
        self.lower, self.upper = emb.joint_limits()
        self.base = np.array(hm.q_home[:7], dtype=float)
        self.base[2] -= frame_positions(hm, hm.q_home, hm.corner_ids)[:, 2].min()  # soles on z = 0

    def neutral(self) -> NDArray[np.float64]:
        """(dof,) the spec's home posture."""
        return np.array(self.hm.q_home[7:], dtype=float)

    def _full(self, q: Any) -> NDArray[np.float64]:
        return np.concatenate([self.base, check_joint_vector(q, len(self.joint_names), self.emb.name)])

    def frame_positions(self, q: Any) -> NDArray[np.float64]:
        """(K, 3) [m] body-map points, canonical frame, base at the standing home pose."""
        import pinocchio as pin

        pin.framesForwardKinematics(self.hm.model, self.data, self._full(q))
        return np.array([self.data.oMf[i].translation for i in self.hm.point_ids])

    def frame_jacobians(self, q: Any) -> NDArray[np.float64]:
        """(K, 3, dof) point Jacobians w.r.t. the actuated joints [m/rad] (base held)."""
        import pinocchio as pin

        m, d = self.hm.model, self.data
        qf = self._full(q)
        pin.computeJointJacobians(m, d, qf)
        pin.updateFramePlacements(m, d)
        return np.stack([pin.getFrameJacobian(m, d, i, pin.LOCAL_WORLD_ALIGNED)[:3, 6:] for i in self.hm.point_ids])

    def sample_configurations(self, rng: np.random.Generator, n: int) -> NDArray[np.float64]:
        """(n, dof) a standing robot moving its arms and waist: random amplitudes and phases of 0.6 Hz sines about a
        point between home and mid-range, within limits; legs at home (a retargeting input with feet in contact).
        A motion that self-collides on the model's meshes is drawn again (the retargeting avoids self-collision,
        so such a pose is not a reachable target), up to 50 draws."""
        for _ in range(50):
            q = self._draw(rng, n)
            collide = self.emb._self_collisions(np.hstack([np.tile(self.base, (n, 1)), q]))
            if collide is None or not collide.any():
                return q
        return q

    def _draw(self, rng: np.random.Generator, n: int) -> NDArray[np.float64]:
        hm = self.hm
        t = np.arange(n)[:, None] / FPS
        q = np.tile(hm.q_home[7:], (n, 1))
        moving = [i for i, name in enumerate(hm.joints) if any(k in name for k in UPPER_BODY)]
        amp = rng.uniform(0.2, 0.5, len(moving)) * np.sign(rng.standard_normal(len(moving)))
        phase = rng.uniform(0, 2 * np.pi, len(moving))
        home = hm.q_home[7:][moving]
        centre = home + 0.3 * (0.5 * (self.lower[moving] + self.upper[moving]) - home)
        q[:, moving] = np.clip(centre + amp * np.sin(2 * np.pi * 0.6 * t + phase), self.lower[moving], self.upper[moving])
        return q

    def retarget_frames(self, positions: NDArray[np.float64], rotations: None = None, sequence: bool = False) -> RobotTrajectory:
        """:meth:`HumanoidEmbodiment.retarget_keypoints` of ``positions`` (T, K, 3) as human keypoints at 30 fps."""
        positions = np.asarray(positions, float)
        return self.emb.retarget_keypoints(positions, np.arange(len(positions)) / FPS)

    def trajectory_frame_positions(self, trajectory: RobotTrajectory) -> NDArray[np.float64]:
        """(T, K, 3) [m] body-map points of a trajectory (its base columns included), canonical frame."""
        import pinocchio as pin

        from rwsdk.embodiments.humanoid.model import configurations

        out = []
        for qf in configurations(self.hm, np.asarray(trajectory.q)):
            pin.framesForwardKinematics(self.hm.model, self.data, qf)
            out.append(np.array([self.data.oMf[i].translation for i in self.hm.point_ids]))  # copies: oMf is reused
        return np.array(out)
