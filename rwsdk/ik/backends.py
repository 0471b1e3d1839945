"""IK backends behind one signature, and what each one can do.

Every backend is one module exposing ``INFO`` (:class:`BackendInfo`), ``unsupported(model) -> str | None``
(why it cannot handle this model, or None) and ``solve(model, targets, q_init, options) -> BackendOutput``.
"""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass, replace
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from rwsdk.errors import BackendUnavailableError

if TYPE_CHECKING:
    from rwsdk.kinematics.model import RobotModel

BACKEND_MODULES = {
    "builtin": "rwsdk.ik.builtin",
    "pink": "rwsdk.ik.pink_backend",
    "mink": "rwsdk.ik.mink_backend",
    "placo": "rwsdk.ik.placo_backend",
}


@dataclass(frozen=True)
class BackendInfo:
    """Capabilities of an IK backend.

    Attributes:
        name: backend name (``--ik-backend``).
        requires: Python modules it imports.
        formats: model source formats it accepts (``"urdf"``, ``"mjcf"``).
        velocity_limits: enforces ``IKOptions.dt`` velocity limits inside its solve (else q is clipped to
            the velocity box after each frame and the residual reported as is).
        collision_avoidance: re-solves colliding frames (all backends check and flag them).
        installed: every required module is importable (found, not imported).
        description: one line.
    """

    name: str
    requires: tuple[str, ...]
    formats: tuple[str, ...]
    velocity_limits: bool
    collision_avoidance: bool
    description: str
    installed: bool = False


@dataclass(frozen=True)
class BackendOutput:
    """What an adapter returns: q (T, n), pos_err (T,) [m], rot_err (T,) [rad], iterations (T,), and
    self_collision (T,) bool when the backend checked it itself (None: the caller checks)."""

    q: np.ndarray
    pos_err: np.ndarray
    rot_err: np.ndarray
    iterations: np.ndarray
    self_collision: np.ndarray | None = None


def _module(name: str) -> ModuleType:
    if name not in BACKEND_MODULES:
        raise BackendUnavailableError(name, "unknown backend", BACKEND_MODULES)
    return importlib.import_module(BACKEND_MODULES[name])


def available_backends() -> dict[str, BackendInfo]:
    """Every known backend -> its capabilities, with ``installed`` telling whether it can be imported."""
    out = {}
    for name in BACKEND_MODULES:
        info: BackendInfo = _module(name).INFO
        installed = all(importlib.util.find_spec(m) is not None for m in info.requires)
        out[name] = replace(info, installed=installed)
    return out


def get_backend(name: str, model: RobotModel) -> ModuleType:
    """The adapter module of ``name``, after checking it is installed and handles ``model``.

    Raises:
        BackendUnavailableError: unknown name, missing dependency, or a model it cannot handle.
    """
    mod = _module(name)
    info: BackendInfo = mod.INFO
    missing = [m for m in info.requires if importlib.util.find_spec(m) is None]
    if missing:
        raise BackendUnavailableError(name, f"missing Python modules {missing} (pip install 'rwsdk[robotics]')")
    if model.source_format not in info.formats:
        raise BackendUnavailableError(
            name, f"needs a {' or '.join(info.formats)} model, {model.name} comes from {model.source_format}"
        )
    reason = mod.unsupported(model)
    if reason:
        raise BackendUnavailableError(name, reason)
    return mod
