"""The ``frame_kinematics`` capability: kinematics of named frames, for embodiments without one TCP chain.

Hands (several fingertips) and floating-base humanoids (many body points) have no single
:class:`rwsdk.kinematics.RobotModel`. They get the same kinematic checks (``embodiment.fk_deterministic``,
``jacobian_fd``, ``neutral_within_limits``, ``ik_roundtrip``, ``unreachable_within_limits``, ``typed_errors``,
``trajectory_roundtrip``) by declaring it and exposing ``conformance_kinematics()``, a zero-argument method
returning an object with the :class:`FrameKinematics` surface: thin adapters over the embodiment's own kinematics and
its real retargeting path.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from rwsdk.errors import NonFiniteError, ShapeError


@runtime_checkable
class FrameKinematics(Protocol):
    """Positions of named frames as a function of the joints, and the retargeting that should reproduce them.

    Attributes:
        joint_names: (n,) the kinematic joints: the first n columns of the embodiment's trajectories.
        frame_names: (F,) the frames whose positions the retargeting aims at (fingertips, body points).
        lower, upper: (n,) finite joint limits [rad or m].
        roundtrip_frames: the frames ``embodiment.ik_roundtrip`` compares (those the retargeting objective weighs).
        roundtrip_tol: ``{"mean": m, "max": m}`` [m]: frame position error of ``embodiment.ik_roundtrip``
            (mean over all frames and configurations; worst frame of one configuration), justified by the
            embodiment (its retargeting objective is not an exact IK).

    Every position is in the embodiment's reference frame (a hand: its palm frame; a humanoid: the
    canonical frame, z up, robot standing with its soles on z = 0 at the home base pose).
    """

    joint_names: tuple[str, ...]
    frame_names: tuple[str, ...]
    roundtrip_frames: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    roundtrip_tol: dict[str, float]

    def neutral(self) -> np.ndarray:
        """(n,) a configuration inside the limits (the rest / home pose)."""
        ...

    def frame_positions(self, q: Any) -> np.ndarray:
        """(F, 3) [m] frame positions at q (n,). Raises an ``rwsdk.errors`` error for NaN / inf / wrong-shape q."""
        ...

    def frame_jacobians(self, q: Any) -> np.ndarray:
        """(F, 3, n) d frame position / d q at q (n,) [m/rad or m/m]."""
        ...

    def sample_configurations(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """(n, n_joints) in-limit configurations, in the order the round trip feeds them (a sequence)."""
        ...

    def retarget_frames(self, positions: np.ndarray) -> Any:
        """The embodiment's real retargeting of inputs built from frame positions (T, F, 3): a RobotTrajectory."""
        ...

    def trajectory_frame_positions(self, trajectory: Any) -> np.ndarray:
        """(T, F, 3) [m] frame positions of a trajectory's q, by the embodiment's own FK (base columns included)."""
        ...


def frame_kinematics(plugin: Any) -> FrameKinematics:
    """The plugin's adapter (``plugin.conformance_kinematics()``)."""
    return plugin.conformance_kinematics()


def check_joint_vector(q: Any, n: int, who: str) -> np.ndarray:
    """Validate one configuration for an adapter: (n,) finite floats.

    Raises:
        ShapeError: not (n,).
        NonFiniteError: NaN or inf.
    """
    q = np.asarray(q, dtype=float)
    if q.shape != (n,):
        raise ShapeError("q", f"({n},) joint vector for {who}", f"shape {q.shape}")
    if not np.all(np.isfinite(q)):
        raise NonFiniteError("q", "finite joint values", "NaN or inf")
    return q
