"""Per-arm settings for the tools downstream of the kinematics: ``[sim]`` (how a simulator should model the arm)
and ``[grasp]`` (default options of the grasp estimator that makes the arm's grasp actions).

Both tables are optional and both need a ``reason``: a setting that departs from the shared defaults must say
what was measured to need it, so that a reader of the spec (and of a replay report) can judge it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from rwsdk.embodiments.toml_table import Table, req
from rwsdk.errors import FileFormatError

CONES = ("pyramidal", "elliptic")
SIM_KEYS = ("armature", "cone", "impratio", "reason")
GRASP_KEYS = ("estimator", "options", "reason")


@dataclass(frozen=True)
class SimSettings:
    """How a simulator models this arm where the simulator's shared defaults do not suit it (``[sim]``).

    Attributes:
        armature: [kg m^2] floor of the arm joints' armature (rotor inertia reflected through the gearbox); None
            keeps the simulator's floor. Light arms need it: a stiff position servo on a joint whose inertia is
            nearly all armature is only resolved at the simulator's step when that inertia is large enough.
        cone: friction cone, ``"pyramidal"`` or ``"elliptic"`` (None: the simulator's default, pyramidal in MuJoCo).
        impratio: ratio of the frictional to the normal constraint impedance (MuJoCo ``impratio``; elliptic cones
            only); larger values let a grasp slip less. None: the simulator's default (1).
        reason: the measurement behind the settings ("" when none is set).
    """

    armature: float | None = None
    cone: str | None = None
    impratio: float | None = None
    reason: str = ""

    @property
    def empty(self) -> bool:
        return self.armature is None and self.cone is None and self.impratio is None

    def to_dict(self) -> dict[str, Any]:
        return {"armature": self.armature, "cone": self.cone, "impratio": self.impratio, "reason": self.reason}


@dataclass(frozen=True)
class GraspDefaults:
    """Default options for the grasp estimator that makes this arm's grasp actions (``[grasp]``).

    Attributes:
        estimator: the estimator plugin they are for (``"robowheel_grasp"``); other estimators get none of them.
        options: keyword options of its ``estimate`` (booleans, numbers, strings); a caller's options win.
        reason: the measurement behind them ("" when there are none).
    """

    estimator: str = "robowheel_grasp"
    options: dict[str, Any] = field(default_factory=dict)
    reason: str = ""

    def for_estimator(self, name: str, given: dict[str, Any]) -> dict[str, Any]:
        """The options to pass to estimator ``name``: these defaults under the caller's ``given`` ones."""
        return {**self.options, **given} if name == self.estimator else dict(given)

    def to_dict(self) -> dict[str, Any]:
        return {"estimator": self.estimator, "options": dict(self.options), "reason": self.reason}


def _check_keys(t: Table, allowed: tuple[str, ...]) -> None:
    unknown = sorted(set(t.data) - set(allowed))
    if unknown:
        raise FileFormatError(t.path, f"[{t.section}]: unknown key(s) {unknown} (expected among {list(allowed)})")


def _reason(t: Table) -> str:
    reason = req(t, "reason", str)
    if not reason.strip():
        raise FileFormatError(t.path, f"[{t.section}].reason must say what was measured, got an empty string")
    return reason


def parse_sim(t: Table | None) -> SimSettings:
    """The ``[sim]`` table (None: the table is absent)."""
    if t is None:
        return SimSettings()
    _check_keys(t, SIM_KEYS)
    armature = req(t, "armature", float) if "armature" in t.data else None
    if armature is not None and not 0.0 < armature <= 10.0:
        raise FileFormatError(t.path, f"[sim].armature must be in (0, 10] kg m^2, got {armature}")
    cone = req(t, "cone", str) if "cone" in t.data else None
    if cone is not None and cone not in CONES:
        raise FileFormatError(t.path, f"[sim].cone must be one of {list(CONES)}, got {cone!r}")
    impratio = req(t, "impratio", float) if "impratio" in t.data else None
    if impratio is not None:
        if not 1.0 <= impratio <= 100.0:
            raise FileFormatError(t.path, f"[sim].impratio must be in [1, 100], got {impratio}")
        if cone != "elliptic":
            raise FileFormatError(
                t.path, f'[sim].impratio applies to elliptic cones only: set cone = "elliptic" (cone is {cone!r})'
            )
    settings = SimSettings(armature, cone, impratio, "")
    if settings.empty:
        raise FileFormatError(t.path, "[sim] sets nothing: give armature, cone or impratio, or leave the table out")
    return SimSettings(armature, cone, impratio, _reason(t))


def parse_grasp(t: Table | None) -> GraspDefaults:
    """The ``[grasp]`` table (None: the table is absent)."""
    if t is None:
        return GraspDefaults()
    _check_keys(t, GRASP_KEYS)
    estimator = req(t, "estimator", str) if "estimator" in t.data else GraspDefaults.estimator
    options = t.sub("options").data
    if not options:
        raise FileFormatError(t.path, "[grasp].options is empty: give an option or leave the table out")
    for key, value in options.items():
        if not isinstance(value, (bool, int, float, str)):
            raise FileFormatError(t.path, f"[grasp].options.{key} must be a boolean, number or string, got {value!r}")
    return GraspDefaults(estimator, dict(options), _reason(t))
