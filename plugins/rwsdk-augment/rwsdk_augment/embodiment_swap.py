"""The ``embodiment_swap`` augmenter: the same canonical demo retargeted to every installed arm (or a list)."""

from __future__ import annotations

from typing import Any

from rwsdk.core.demo import HOIDemo
from rwsdk.core.trajectory import RobotTrajectory
from rwsdk.errors import RwsdkError, ValidationError
from rwsdk_augment.check import acting_hand


class EmbodimentSwap:
    """``augment(demo, embodiments=("all-arms",), skip_failures=True)`` -> one :class:`RobotTrajectory` per embodiment.

    Names and groups (``all-arms``, ...) are expanded by :func:`rwsdk.retargeting.expand_embodiments`. An arm
    that cannot retarget the demo is left out (with ``skip_failures``) and named in each trajectory's
    ``metadata["embodiment_swap_failures"]``; otherwise its error is raised.
    """

    name = "embodiment_swap"

    def augment(
        self, demo: HOIDemo, embodiments: tuple[str, ...] | list[str] = ("all-arms",), skip_failures: bool = True, **options: Any
    ) -> list[RobotTrajectory]:
        from rwsdk.retargeting import expand_embodiments, retarget

        if options:
            raise ValidationError("embodiment_swap.options", "embodiments, skip_failures", str(sorted(options)))
        from rwsdk.actions import CanonicalActions

        if isinstance(demo, CanonicalActions):  # retarget makes the embodiment's own actions (its spec's grasp options)
            demo = demo.demo
        if demo.frame != "canonical":
            raise ValidationError("embodiment_swap.demo.frame", "'canonical'", repr(demo.frame))
        hand = acting_hand(demo)
        out, failures = [], {}
        for name in expand_embodiments(list(embodiments)):
            try:
                out.append(retarget(demo, name, hand=hand))
            except RwsdkError as exc:
                if not skip_failures:
                    raise
                failures[name] = f"{type(exc).__name__}: {exc}"
        for tr in out:
            tr.metadata["embodiment_swap_failures"] = dict(failures)
        return out
