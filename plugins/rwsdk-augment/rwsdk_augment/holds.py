"""Where a demo holds an object: the hold segments the augmenters remap, taken from the canonical actions.

A recording has no labelled segments (a TACO or HOT3D take); the grasp estimator finds them and the canonical
actions carry them (``rwsdk.canonical_actions(demo, hands=...)``: ``actions.grasps[side].segments``). The
augmenters that need a hold (``trajectory``, ``object_swap``) take it from there, in this order:

1. an :class:`rwsdk.CanonicalActions` given in place of the demo: the segments of its gripper actions;
2. the demo's own ``hold`` segments that name an object (a generated demo is labelled by its generator);
3. otherwise :func:`rwsdk.canonical_actions` runs the grasp estimator (default ``robowheel_grasp``) for every hand
   side of the demo.

A hold counts only when it names one of the demo's objects: the estimator's pinch state (no object near the hand)
closes the gripper but holds nothing. Where no side holds an object the augmenter is refused with
:class:`rwsdk_augment.AugmentationRejected` (``rwsdk run`` records the reason and goes on).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from rwsdk.core.demo import HOIDemo, Segment
from rwsdk.errors import RwsdkError, ValidationError
from rwsdk_augment.check import AugmentationRejected


@dataclass(frozen=True)
class Holds:
    """The hand that holds, the object it holds and the segments that say so.

    Attributes:
        demo: the canonical demo (of the actions, when actions were given).
        side: the holding hand.
        object: name of the held object (an object of ``demo``).
        segments: every segment of ``side`` from the source (hold and open), in frame order.
        source: ``"demo segments"``, ``"canonical actions"`` or ``"grasp estimator <name>"``.
    """

    demo: HOIDemo
    side: str
    object: str
    segments: tuple[Segment, ...]
    source: str

    @property
    def holds(self) -> tuple[Segment, ...]:
        """The ``hold`` segments of :attr:`object`, in frame order."""
        return tuple(s for s in self.segments if s.label == "hold" and s.object == self.object)

    @property
    def first_start(self) -> int:
        return min(s.start for s in self.holds)

    @property
    def last_end(self) -> int:
        return max(s.end for s in self.holds)

    def record(self) -> dict[str, Any]:
        """JSON-ready: source, side, object and the hold intervals (``provenance["augmentation"]``)."""
        return {
            "holds_source": self.source, "hand": self.side, "held_object": self.object,
            "holds": [[s.start, s.end] for s in self.holds],
        }  # fmt: skip

    def labelled_demo(self, demo: HOIDemo) -> HOIDemo:
        """``demo`` with these segments as its own where it has no ``hold`` segment (so the replay judges the held
        object and ``acting_hand`` picks the holding side); a demo with labelled holds keeps its segments."""
        if any(s.label == "hold" for s in demo.segments):
            return demo
        return demo.replace(segments=self.segments)


def _describe(side: str, segments: tuple[Segment, ...]) -> str:
    if not segments:
        return f"{side}: no segment"
    parts = [f"{s.label} [{s.start}, {s.end}) " + (f"of {s.object}" if s.object else "on no object (pinch)") for s in segments]
    return f"{side}: " + ", ".join(parts)


def _pick(demo: HOIDemo, per_side: dict[str, tuple[Segment, ...]], source: str, augmenter: str) -> Holds:
    names = {o.name for o in demo.objects}
    best: tuple[int, str, str] | None = None
    for side, segs in per_side.items():
        held = [s for s in segs if s.label == "hold" and s.object in names]
        if not held:
            continue
        obj = held[0].object
        frames = sum(s.end - s.start for s in held if s.object == obj)
        if best is None or frames > best[0]:
            best = (frames, side, obj)
    if best is None:
        found = "; ".join(_describe(side, segs) for side, segs in per_side.items()) or "no hand"
        raise AugmentationRejected(augmenter, f"no hold of an object ({source}: {found})")
    _, side, obj = best
    return Holds(demo, side, obj, tuple(sorted(per_side[side], key=lambda s: s.start)), source)


def find_holds(
    demo: Any,
    augmenter: str,
    grasp_estimator: str | None = None,
    estimator_options: dict[str, Any] | None = None,
) -> Holds:
    """The holds of ``demo`` (an :class:`rwsdk.HOIDemo` in the canonical frame or :class:`rwsdk.CanonicalActions`),
    found as the module doc says; with several holding sides, the one holding its object longest. Naming
    ``grasp_estimator`` runs that estimator (with ``estimator_options``) even on a labelled demo.

    Raises:
        AugmentationRejected: no side holds an object (the reason lists what each side's segments say).
        ValidationError: not a demo or actions, or not in the canonical frame.
    """
    from rwsdk.actions import DEFAULT_GRASP_ESTIMATOR, CanonicalActions, canonical_actions

    if isinstance(demo, CanonicalActions):
        per_side = {side: tuple(g.segments) for side, g in demo.grasps.items()}
        return _pick(demo.demo, per_side, "canonical actions", augmenter)
    if not isinstance(demo, HOIDemo):
        raise ValidationError(f"{augmenter}(demo)", "an rwsdk.HOIDemo or rwsdk.CanonicalActions", type(demo).__name__)
    if demo.frame != "canonical":
        raise ValidationError(f"{augmenter}.demo.frame", "'canonical'", repr(demo.frame))
    labelled = [s for s in demo.segments if s.label == "hold" and s.object is not None]
    if labelled and grasp_estimator is None:
        sides = [h.side for h in demo.hands]
        per_side = {side: tuple(s for s in demo.segments if s.hand in (side, None)) for side in sides}
        return _pick(demo, per_side, "demo segments", augmenter)
    name = grasp_estimator or DEFAULT_GRASP_ESTIMATOR
    sides = tuple(h.side for h in demo.hands)
    if not sides:
        raise AugmentationRejected(augmenter, "no hand track: no grasp to find")
    per_side, failed = {}, []
    for side in sides:
        try:
            actions = canonical_actions(demo, hands=(side,), grasp_estimator=name, estimator_options=estimator_options)
        except RwsdkError as exc:  # e.g. a hand with no usable frame: that side holds nothing, and the reason says why
            failed.append(f"{side}: {type(exc).__name__}: {exc}")
            continue
        per_side[side] = tuple(actions.grasps[side].segments)
    try:
        return _pick(demo, per_side, f"grasp estimator {name}", augmenter)
    except AugmentationRejected as exc:
        if not failed:
            raise
        raise AugmentationRejected(augmenter, f"{exc.reason}; {'; '.join(failed)}") from None
