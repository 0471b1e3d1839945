"""The replay check every augmented demo passes before it is kept, and the rejection error."""

from __future__ import annotations

from typing import Any

from rwsdk.core.demo import HOIDemo
from rwsdk.errors import RwsdkError


class AugmentationRejected(RwsdkError):
    """An augmenter refused a demo (``reason`` says why, e.g. a screw motion about z for the mirror)."""

    def __init__(self, augmenter: str, reason: str):
        self.augmenter, self.reason = augmenter, reason
        super().__init__(f"{augmenter}: {reason}")


def acting_hand(demo: HOIDemo) -> str:
    """Side of the hand the demo's segments name (the only hand when they name none): the one to retarget."""
    sides = [s.hand for s in demo.segments if s.hand] or [h.side for h in demo.hands]
    if not sides:
        from rwsdk.errors import ValidationError

        raise ValidationError("HOIDemo.hands", "at least one hand", "none")
    return sides[0]


def keep_replayable(
    demos: list[HOIDemo], embodiment: str | Any, simulator: str = "mujoco", mode: str = "auto"
) -> list[tuple[HOIDemo, Any, Any]]:
    """Retarget every demo to ``embodiment`` and replay it; (demo, trajectory, report) of those that succeed.

    Each demo is retargeted with its acting hand (:func:`acting_hand`). A demo whose retargeting or replay
    raises an rwsdk error is dropped like a failed replay.
    """
    from rwsdk.plugins.registry import get_plugin
    from rwsdk.retargeting import get_embodiment, retarget

    emb = get_embodiment(embodiment) if isinstance(embodiment, str) else embodiment
    sim = get_plugin("simulator", simulator)
    kept = []
    for demo in demos:
        try:
            traj = retarget(demo, emb, hand=acting_hand(demo))  # canonical actions, then the embodiment
            rep = sim.replay(emb, traj, demo, mode=mode)
        except RwsdkError:
            continue
        if rep.success:
            kept.append((demo, traj, rep))
    return kept
