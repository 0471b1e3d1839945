"""The one kinematics protocol every embodiment kind is checked through: named frames as functions of the joints.

:class:`FrameKinematics` is the kinematics: frame positions and their Jacobians (and, where the frames have an
orientation, rotations and angular Jacobians). :class:`rwsdk.kinematics.RobotModel` implements it (one oriented
frame, the TCP); a hand's fingertips and a humanoid's body points implement it through the adapter their
embodiment's ``conformance_kinematics()`` returns (the ``frame_kinematics`` capability).

:class:`FrameRetargeting` adds what the retargeting checks need: how to sample configurations, the embodiment's
real retargeting of frame targets, and how close it must come. :func:`frame_kinematics` gives it for any plugin:
the plugin's own adapter (``frame_kinematics``), or :class:`ModelFrames` over the plugin's RobotModel and its
``retarget_actions`` (``kinematics`` + ``ik``). Each kinematic check in ``checks_embodiment_model`` /
``checks_embodiment_ik`` (``embodiment.fk_deterministic``, ``jacobian_fd``, ``neutral_within_limits``,
``ik_roundtrip``, ``unreachable_within_limits``, ``typed_errors``, ``trajectory_roundtrip``) is written once over it.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from rwsdk.errors import NonFiniteError, ShapeError
from rwsdk.plugins.capabilities import has_capability


@runtime_checkable
class FrameKinematics(Protocol):
    """Positions of named frames as a function of the joints.

    Attributes:
        joint_names: (n,) the kinematic joints: the first n columns of the embodiment's trajectories.
        frame_names: (F,) the frames (a TCP, fingertips, body points).
        lower, upper: (n,) joint limits [rad or m]; -inf / +inf only for a continuous joint.

    Frames with an orientation say so with a true ``oriented`` attribute (absent means False) and also have
    ``frame_rotations(q)`` (F, 3, 3) and ``frame_angular_jacobians(q)`` (F, 3, n) [world axes]. Every position is in
    the embodiment's reference frame (an arm: the caller frame; a hand: its palm frame; a humanoid: the canonical
    frame, z up, robot standing with its soles on z = 0 at the home base pose).
    """

    joint_names: tuple[str, ...]
    frame_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray

    def neutral(self) -> np.ndarray:
        """(n,) a configuration inside the limits (the rest / home pose)."""
        ...

    def frame_positions(self, q: Any) -> np.ndarray:
        """(F, 3) [m] frame positions at q (n,). Raises an ``rwsdk.errors`` error for NaN / inf / wrong-shape q."""
        ...

    def frame_jacobians(self, q: Any) -> np.ndarray:
        """(F, 3, n) d frame position / d q at q (n,) [m/rad or m/m]."""
        ...


@runtime_checkable
class FrameRetargeting(FrameKinematics, Protocol):
    """:class:`FrameKinematics` plus the embodiment's retargeting of frame targets, for the retargeting checks.

    Attributes:
        roundtrip_frames: the frames ``embodiment.ik_roundtrip`` compares (those the retargeting objective weighs).
        roundtrip_tol: ``{"max": m}`` [m] worst frame of one configuration for it to count as reached, optional
            ``"mean"`` [m] (over all frames and configurations) and, for oriented frames, ``"rot"`` [rad]; justified
            by the embodiment (a retargeting objective that is not an exact IK gets looser bounds).

    Optional attributes (absent means the default): ``residual_frame`` (None): the frame whose position error the
    trajectory's ``pos_residual`` and ``converged`` report (then checked against independent FK, and no frame of
    an unreachable target may claim convergence); ``invalid_frames`` (False): ``retarget_frames`` takes NaN targets
    as invalid frames.
    """

    roundtrip_frames: tuple[str, ...]
    roundtrip_tol: dict[str, float]

    def sample_configurations(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """(n, n_joints) in-limit configurations for the round trip."""
        ...

    def retarget_frames(self, positions: np.ndarray, rotations: np.ndarray | None = None, sequence: bool = False) -> Any:
        """The embodiment's real retargeting of frame targets (T, F, 3) [m] (rotations (T, F, 3, 3) for oriented
        frames): a RobotTrajectory with T frames. ``sequence``: the targets are one continuous motion (else each
        frame is an independent configuration; an adapter may still solve them as one sequence)."""
        ...

    def trajectory_frame_positions(self, trajectory: Any) -> np.ndarray:
        """(T, F, 3) [m] frame positions of a trajectory's q, by the embodiment's own FK (base columns included)."""
        ...


def frame_kinematics(plugin: Any) -> FrameRetargeting:
    """The plugin's :class:`FrameRetargeting`: its own adapter (``frame_kinematics`` capability,
    ``plugin.conformance_kinematics()``) or :class:`ModelFrames` over its RobotModel (``kinematics``)."""
    if has_capability(plugin, "frame_kinematics"):
        return plugin.conformance_kinematics()
    return ModelFrames(plugin)


def trajectory_q(traj: Any, joint_names: tuple[str, ...]) -> np.ndarray:
    """(T, n) the columns of ``traj.q`` of ``joint_names``, by name."""
    idx = [list(traj.joint_names).index(j) for j in joint_names]
    return np.asarray(traj.q)[:, idx]


class ModelFrames:
    """:class:`FrameRetargeting` of an embodiment with a :class:`rwsdk.kinematics.RobotModel`: the model's one frame
    (the TCP) and the plugin's ``retarget_actions`` on TCP poses.

    Round trip: each configuration is retargeted on its own (a one-frame GraspAction: random reachable poses are
    not one motion), reached within 1 mm / 0.01 rad; ``pos_residual`` / ``converged`` report the TCP.
    """

    oriented = True
    invalid_frames = True

    def __init__(self, plugin: Any):
        self.roundtrip_tol = {"max": 1e-3, "rot": 1e-2}  # [m], [rad]: a reached pose
        self.plugin = plugin
        self.model = plugin.model
        m = self.model
        self.joint_names = tuple(m.joint_names)
        self.frame_names = tuple(m.frame_names)
        self.roundtrip_frames = self.frame_names
        self.residual_frame = self.frame_names[0]
        self.lower, self.upper = np.asarray(m.lower, float), np.asarray(m.upper, float)
        self.continuous = np.asarray(getattr(m, "continuous", np.zeros(len(self.joint_names), bool)), bool)

    def neutral(self) -> np.ndarray:
        return self.model.neutral()

    def sampling_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.model.sampling_bounds()

    def frame_positions(self, q: Any) -> np.ndarray:
        return self.model.frame_positions(q)

    def frame_rotations(self, q: Any) -> np.ndarray:
        return self.model.frame_rotations(q)

    def frame_jacobians(self, q: Any) -> np.ndarray:
        return self.model.frame_jacobians(q)

    def frame_angular_jacobians(self, q: Any) -> np.ndarray:
        return self.model.frame_angular_jacobians(q)

    def sample_configurations(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """(n, n_joints) collision-free configurations inside the limits (continuous joints over one turn)."""
        from rwsdk.conformance.fixtures import random_configurations

        return random_configurations(self.model, rng, n)

    def retarget_frames(self, positions: np.ndarray, rotations: np.ndarray | None = None, sequence: bool = False) -> Any:
        from rwsdk.conformance.fixtures import grasp_from_poses

        T = np.tile(np.eye(4), (len(positions), 1, 1))
        T[:, :3, 3] = positions[:, 0]
        if rotations is not None:
            T[:, :3, :3] = rotations[:, 0]
        valid = np.isfinite(T).all(axis=(1, 2))
        if sequence or len(T) == 1:
            return self.plugin.retarget_actions(grasp_from_poses(T, valid=valid if not valid.all() else None))
        return _stack([self.plugin.retarget_actions(grasp_from_poses(P[None])) for P in T])

    def trajectory_frame_positions(self, trajectory: Any) -> np.ndarray:
        return np.stack([self.model.frame_positions(q) for q in trajectory_q(trajectory, self.joint_names)])

    def trajectory_frame_rotations(self, trajectory: Any) -> np.ndarray:
        return np.stack([self.model.frame_rotations(q) for q in trajectory_q(trajectory, self.joint_names)])


def _stack(trajs: list[Any]) -> Any:
    """One-frame trajectories of independent configurations as one trajectory (frame t = trajs[t]), for the checks."""
    import dataclasses

    first = trajs[0]
    fields = {}
    for f in dataclasses.fields(first):  # the per-frame arrays (first axis = the one frame), frame after frame
        values = [getattr(t, f.name) for t in trajs]
        if f.name != "timestamps" and all(isinstance(v, np.ndarray) and v.ndim and len(v) == 1 for v in values):
            fields[f.name] = np.concatenate(values)
    return dataclasses.replace(first, timestamps=np.arange(len(trajs)) / 30.0, **fields)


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
