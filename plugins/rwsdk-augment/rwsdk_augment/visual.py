"""The ``visual`` augmenter: the same demo seen ``count`` times under different seeded visual randomizations.

Motion, object and segments are unchanged; each output records its draw in ``provenance["augmentation"]``
(``{"name": "visual", "index", "seed", "options"}``). Renderers that honour it (the batch pipeline's frame grabber,
:func:`render_randomization`) render that demo's observations from a randomized visual copy of the MuJoCo scene
(:mod:`rwsdk_mujoco.randomize`: table and background textures, lights, distractors clear of the robot's swept
volume, camera jitter). The physics replay is the same for every output, so each passes the replay check exactly
when the source does.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rwsdk.core.demo import HOIDemo
from rwsdk.errors import MissingDependencyError, ValidationError

NAME = "visual"


def _randomization_type() -> Any:
    try:
        from rwsdk_mujoco import VisualRandomization
    except ImportError:
        raise MissingDependencyError("rwsdk_mujoco", "visual", "rwsdk-augment") from None
    return VisualRandomization


def render_randomization(demo: HOIDemo) -> dict[str, Any] | None:
    """The ``VisualRandomization`` fields (seed included) of the demo's last ``visual`` augmentation, or None."""
    records = [a for a in demo.provenance.get("augmentation", []) if isinstance(a, dict) and a.get("name") == NAME]
    if not records:
        return None
    return {**records[-1]["options"], "seed": int(records[-1]["seed"])}


class VisualAugmenter:
    """``augment(demo, count=2, seed=0, **randomization)`` -> ``count`` copies of ``demo``, one draw each.

    ``randomization``: fields of :class:`rwsdk_mujoco.randomize.VisualRandomization` other than ``seed``
    (``distractors``, ``lights``, ``camera_pos_std``, ...). The per-copy seeds come from
    ``np.random.default_rng(seed)``.

    Raises:
        ValidationError: not canonical, ``count`` < 1, an unknown or bad randomization option.
        MissingDependencyError: rwsdk-mujoco is not installed.
    """

    name = NAME

    def augment(self, demo: HOIDemo, count: int = 2, seed: int = 0, **randomization: Any) -> list[HOIDemo]:
        if demo.frame != "canonical":
            raise ValidationError("visual.demo.frame", "'canonical'", repr(demo.frame))
        if not isinstance(count, int) or isinstance(count, bool) or count < 1:
            raise ValidationError("visual.count", "an integer >= 1", repr(count))
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            raise ValidationError("visual.seed", "an integer >= 0", repr(seed))
        if "seed" in randomization:
            raise ValidationError("visual.options", "seed given once (the augmenter's own)", "seed in the options")
        vr = _randomization_type()
        vr.of({**randomization, "seed": 0})  # validates the options before any work
        seeds = np.random.default_rng(seed).integers(0, 2**31 - 1, count)
        out = []
        for k, s in enumerate(seeds):
            prov = dict(demo.provenance)
            record = {"name": NAME, "index": k, "seed": int(s), "options": dict(randomization)}
            prov["augmentation"] = [*prov.get("augmentation", []), record]
            out.append(demo.replace(provenance=prov))
        return out
