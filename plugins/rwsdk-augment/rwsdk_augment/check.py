"""The replay check every augmented demo passes before it is kept, and the rejection error."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from rwsdk.core.demo import HOIDemo
from rwsdk.errors import RwsdkError


class AugmentationRejected(RwsdkError):
    """An augmenter refused a demo (``reason`` says why, e.g. a screw motion about z for the mirror)."""

    def __init__(self, augmenter: str, reason: str):
        self.augmenter, self.reason = augmenter, reason
        super().__init__(f"{augmenter}: {reason}")


def acting_hand(demo: HOIDemo) -> str:
    """Side of the hand the demo's segments name (the only hand when they name none): the one to retarget.
    An :class:`rwsdk.CanonicalActions` answers for its demo."""
    from rwsdk.actions import CanonicalActions

    if isinstance(demo, CanonicalActions):
        demo = demo.demo
    sides = [s.hand for s in demo.segments if s.hand] or [h.side for h in demo.hands]
    if not sides:
        from rwsdk.errors import ValidationError

        raise ValidationError("HOIDemo.hands", "at least one hand", "none")
    return sides[0]


@dataclass
class ReplayOutcome:
    """One demo through the replay check: its trajectory and report (None where retargeting or replay raised),
    whether it is kept, and why not (the report's reason, or the rwsdk error)."""

    demo: HOIDemo
    trajectory: Any
    report: Any
    kept: bool
    reason: str


def replay_outcomes(
    demos: list[HOIDemo],
    embodiment: str | Any,
    simulator: str = "mujoco",
    mode: str = "auto",
    retarget_options: dict[str, Any] | None = None,
    replay_options: dict[str, Any] | None = None,
) -> list[ReplayOutcome]:
    """Retarget every demo to ``embodiment`` (acting hand, :func:`acting_hand`; ``retarget_options`` go to
    :func:`rwsdk.retarget`, e.g. ``retime=True`` or ``estimator_options``) and replay it (``replay_options``:
    the simulator's tolerances, e.g. ``hold_rot_tol``); one :class:`ReplayOutcome` per demo, in order.
    A demo whose retargeting or replay raises an rwsdk error is not kept, with the error as its reason."""
    from rwsdk.plugins.registry import get_plugin
    from rwsdk.retargeting import get_embodiment, retarget

    emb = get_embodiment(embodiment) if isinstance(embodiment, str) else embodiment
    sim = get_plugin("simulator", simulator)
    out = []
    for demo in demos:
        traj = rep = None
        try:
            traj = retarget(demo, emb, hand=acting_hand(demo), **dict(retarget_options or {}))
            rep = sim.replay(emb, traj, demo, mode=mode, **dict(replay_options or {}))
        except RwsdkError as exc:
            out.append(ReplayOutcome(demo, traj, rep, False, f"{type(exc).__name__}: {exc}"))
            continue
        out.append(ReplayOutcome(demo, traj, rep, bool(rep.success), "" if rep.success else rep.reason))
    return out


def keep_replayable(
    demos: list[HOIDemo],
    embodiment: str | Any,
    simulator: str = "mujoco",
    mode: str = "auto",
    retarget_options: dict[str, Any] | None = None,
    replay_options: dict[str, Any] | None = None,
) -> list[tuple[HOIDemo, Any, Any]]:
    """Retarget every demo to ``embodiment`` and replay it; (demo, trajectory, report) of those that succeed.

    Each demo is retargeted with its acting hand (:func:`acting_hand`). A demo whose retargeting or replay
    raises an rwsdk error is dropped like a failed replay (:func:`replay_outcomes` says why each one was dropped).
    """
    outcomes = replay_outcomes(demos, embodiment, simulator, mode, retarget_options, replay_options)
    return [(o.demo, o.trajectory, o.report) for o in outcomes if o.kept]
