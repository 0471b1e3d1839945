"""The per-episode result of a replay."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

MODES = ("physics", "weld", "kinematic")


@dataclass(frozen=True)
class ReplayReport:
    """Outcome of one replay.

    Attributes:
        embodiment: embodiment name.
        mode: ``"physics"`` (fingers close on the object, friction holds it), ``"weld"`` (an explicit weld
            constraint holds the object during hold segments, used where the model has no fingers) or
            ``"kinematic"`` (joint positions set directly, no dynamics, no objects).
        success: the object followed the human's while held (each hold's ``holds`` check passes: lifted where the
            human lifted it, within ``pos_tol`` (and ``hold_rot_tol`` when set) of the human's object at the end of
            the hold), was not dropped while held, and ended within tolerance of the demo's final pose (kinematic
            mode: the simulated TCP followed the trajectory's FK within ``pos_tol``).
        failure_frame: first frame where it failed (None on success).
        reason: why it failed ("" on success).
        ee_error_max / ee_error_mean: [m] simulated TCP vs the trajectory's FK TCP.
        max_penetration: [m] deepest contact penetration seen.
        contact_events: robot-object contact onsets.
        slip_events: frames while held where the object moved > 2 mm relative to the TCP.
        object_pos_error / object_rot_error: [m] / [rad] final object pose vs the demo's final pose.
        object_tilt_error: [rad] angle between the final and the demo's final object z axes.
        gripper_model: where the simulated fingers come from: ``"model file"``, the composed gripper MJCF, or
            ``"none"`` (weld / kinematic modes on an arm whose fingers were not composed).
        dropped: the object left the gripper during a hold segment.
        grasp_frames: frames where a grasp was established (hold start per held segment).
        frames, sim_seconds: trajectory length and simulated time [s] (no wall-clock time: reports are deterministic).
        object: the demo object the report judges (None in kinematic mode).
        other_objects: the other simulated objects: name -> ``{"body": "free" | "fixed", "displacement": m}``
            (largest distance from its start over the replay; a fixed body does not move).
        omitted_objects: demo objects not simulated (no mesh, or never a valid pose).
        holds: per hold run, :meth:`rwsdk_mujoco.follow.HoldFollow.as_dict` (start, end, pos_error [m], rot_error
            [rad], human_lift / sim_lift [m], reason).
        hand: physical replay of a hand or arm + hand (:mod:`rwsdk_mujoco.hand_physics`): the wrist, where the hold
            frames came from, the grasp-closure step added (``squeeze_rad``, ``squeeze_max_rad``, ``squeezed_frames``
            per finger) and the servo limits; empty for arms.
        setdown: physics mode, per hold run, :meth:`rwsdk_mujoco.setdown.SetDownEvent.as_dict` (the closed-loop
            set-down: where the descent started, the largest TCP correction, the touch-down and release frames, how
            long it waited and how much lower it went; ``reason`` when the run was left open loop).
    """

    embodiment: str
    mode: str
    success: bool
    failure_frame: int | None
    reason: str
    ee_error_max: float
    ee_error_mean: float
    max_penetration: float
    contact_events: int
    slip_events: int
    object_pos_error: float | None
    object_rot_error: float | None
    dropped: bool
    grasp_frames: tuple[int, ...] = ()
    frames: int = 0
    sim_seconds: float = 0.0
    tolerances: dict[str, float | None] = field(default_factory=dict)
    object_tilt_error: float | None = None
    gripper_model: str = ""
    object: str | None = None
    other_objects: dict[str, dict[str, Any]] = field(default_factory=dict)
    omitted_objects: tuple[str, ...] = ()
    holds: tuple[dict[str, Any], ...] = ()
    hand: dict[str, Any] = field(default_factory=dict)
    setdown: tuple[dict[str, Any], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict."""
        d = asdict(self)
        d["grasp_frames"] = list(self.grasp_frames)
        d["omitted_objects"] = list(self.omitted_objects)
        d["holds"] = [dict(h) for h in self.holds]
        d["setdown"] = [dict(e) for e in self.setdown]
        return d
