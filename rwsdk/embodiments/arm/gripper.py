"""Parallel-gripper stroke mapping: closure g in [0, 1] -> finger joint values.

The mapping is linear per driven joint between its ``open`` (g = 0) and ``closed`` (g = 1) value.
Mimic joints follow a driven joint as ``q_mimic = multiplier * q_driver + offset`` (the URDF rule).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rwsdk.embodiments.toml_table import Table, req, req_floats, req_strs
from rwsdk.errors import FileFormatError, ValidationError


@dataclass(frozen=True)
class Mimic:
    """A finger joint that follows ``driver``: q = multiplier * q_driver + offset."""

    joint: str
    driver: str
    multiplier: float
    offset: float


@dataclass(frozen=True)
class GripperSpec:
    """A parallel gripper.

    Attributes:
        name: product name, e.g. ``"Robotiq 2F-85"``.
        joints: driven finger joints (columns appended to the arm joints in a trajectory).
        open: (k,) joint values at closure 0 [rad or m].
        closed: (k,) joint values at closure 1.
        stroke: [m] change of the finger gap from open to closed.
        in_model: whether the finger joints are part of the kinematic model file.
        mimic: joints that follow a driven joint (not trajectory columns).
        source: where the joint values and stroke come from.
        collision_from_visual: finger links the model file gives visual meshes only; a simulator gives them
            collision geometry from those meshes (convex pieces), so the fingers can touch the object.
        sim_grasp: ``"physics"`` (a simulator's default: the fingers hold the object by friction) or ``"weld"``
            (the default replay grasp is an explicit weld: declared for grippers measured not to hold the
            generated demos' object; ``sim_grasp_reason`` says why).
        sim_grasp_reason: the measurement behind ``sim_grasp = "weld"`` ("" for physics).
        servo_kp: [N m/rad or N/m] stiffness of a simulator's position servo on each driven finger joint
            (None: the simulator's default).
        servo_force: [N m or N] that servo's force limit (None: the simulator's default).
        symmetric: the gripper is the same after a half turn about its approach axis (two identical fingers
            closing on the centre line): the IK may then take the target turned by pi about z where that reaches
            more frames (:meth:`rwsdk.embodiments.arm.ArmEmbodiment.retarget_actions`). False unless declared.
    """

    name: str
    joints: tuple[str, ...]
    open: NDArray[np.float64]
    closed: NDArray[np.float64]
    stroke: float
    in_model: bool
    mimic: tuple[Mimic, ...]
    source: str
    collision_from_visual: tuple[str, ...] = ()
    sim_grasp: str = "physics"
    sim_grasp_reason: str = ""
    servo_kp: float | None = None
    servo_force: float | None = None
    symmetric: bool = False

    def joint_values(self, closure: ArrayLike) -> NDArray[np.float64]:
        """Driven joint values for ``closure``: (T,) in [0, 1] -> (T, k).

        Raises:
            ValidationError: a closure value is not finite or outside [0, 1].
        """
        g = np.asarray(closure, dtype=float)
        if g.ndim != 1 or not np.isfinite(g).all() or (g < 0).any() or (g > 1).any():
            raise ValidationError(
                f"gripper({self.name}).closure", "finite (T,) values in [0, 1]", repr(g if g.size < 8 else g.shape)
            )
        return self.open[None, :] + g[:, None] * (self.closed - self.open)[None, :]

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "joints": list(self.joints),
            "open": self.open.tolist(),
            "closed": self.closed.tolist(),
            "stroke_m": self.stroke,
            "in_model": self.in_model,
            "mimic": [vars(m) for m in self.mimic],
            "source": self.source,
            "collision_from_visual": list(self.collision_from_visual),
            "sim_grasp": self.sim_grasp,
            "sim_grasp_reason": self.sim_grasp_reason,
            "servo_kp": self.servo_kp,
            "servo_force": self.servo_force,
            "symmetric": self.symmetric,
        }


def parse_gripper(t: Table) -> GripperSpec:
    """Build a :class:`GripperSpec` from the ``[gripper]`` table of a spec."""
    joints = tuple(req_strs(t, "joints"))
    k = len(joints)
    opened, closed = np.array(req_floats(t, "open", k)), np.array(req_floats(t, "closed", k))
    if np.allclose(opened, closed):
        raise FileFormatError(t.path, "[gripper].open and [gripper].closed are equal: the gripper would never move")
    stroke = req(t, "stroke", float)
    if not 0 < stroke < 0.5:
        raise FileFormatError(t.path, f"[gripper].stroke must be in (0, 0.5) m, got {stroke}")
    in_model = t.data.get("in_model")
    if not isinstance(in_model, bool):
        raise FileFormatError(t.path, f"[gripper].in_model must be true or false, got {in_model!r}")
    mimics = []
    for i, m in enumerate(t.data.get("mimic", [])):
        if not isinstance(m, dict):
            raise FileFormatError(t.path, f"[gripper].mimic[{i}] must be a table")
        mt = Table(m, t.path, f"gripper.mimic[{i}]")
        driver = req(mt, "driver", str)
        if driver not in joints:
            raise FileFormatError(t.path, f"[gripper].mimic[{i}].driver {driver!r} is not one of [gripper].joints {list(joints)}")
        mimics.append(Mimic(req(mt, "joint", str), driver, req(mt, "multiplier", float), float(mt.data.get("offset", 0.0))))
    links = tuple(req_strs(t, "collision_from_visual")) if "collision_from_visual" in t.data else ()
    sim_grasp = t.data.get("sim_grasp", "physics")
    if sim_grasp not in ("physics", "weld"):
        raise FileFormatError(t.path, f"[gripper].sim_grasp must be 'physics' or 'weld', got {sim_grasp!r}")
    reason = req(t, "sim_grasp_reason", str) if sim_grasp == "weld" else ""
    servo = []
    for key in ("servo_kp", "servo_force"):
        value = req(t, key, float) if key in t.data else None
        if value is not None and not value > 0:
            raise FileFormatError(t.path, f"[gripper].{key} must be > 0, got {value}")
        servo.append(value)
    symmetric = t.data.get("symmetric", False)
    if not isinstance(symmetric, bool):
        raise FileFormatError(t.path, f"[gripper].symmetric must be true or false, got {symmetric!r}")
    return GripperSpec(
        req(t, "name", str), joints, opened, closed, stroke, in_model, tuple(mimics), req(t, "source", str), links,
        sim_grasp, reason, *servo, symmetric,
    )  # fmt: skip
