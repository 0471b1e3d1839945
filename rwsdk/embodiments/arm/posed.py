"""An arm's model file posed by a joint trajectory: the :class:`rwsdk.kinematics.posed.PosedModel` of a fixed-base arm.

The root body sits at the base pose (constant over the frames); the joints are the arm columns, the gripper
columns the model file has (a gripper the file lacks is left out: the simulator composes it) and every locked
joint of the file at its value; the links are the body each arm joint moves, by the arm's own Pinocchio model.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rwsdk.embodiments.model_source import resolve
from rwsdk.errors import ValidationError
from rwsdk.kinematics.posed import PosedModel

if TYPE_CHECKING:
    from rwsdk.embodiments.arm.embodiment import ArmEmbodiment


def posed_arm(
    arm: ArmEmbodiment, q: NDArray[np.float64], joint_names: tuple[str, ...], base_pose: NDArray[np.float64] | None = None
) -> PosedModel:
    """``arm``'s model file posed by q (T, n) [rad or m] over ``joint_names`` (the arm joints first, then gripper
    columns) with the base at ``base_pose`` (4, 4) (default the spec's, ``arm.model.base_pose``).

    Raises:
        ValidationError: the columns do not start with the arm's joints, or a bad base pose.
    """
    import pinocchio as pin

    model = arm.model
    dof = model.nq
    where = f"{arm.name}.posed_model"
    q = np.asarray(q, float)
    if tuple(joint_names[:dof]) != tuple(model.joint_names) or q.ndim != 2 or q.shape[1] != len(joint_names):
        raise ValidationError(f"{where}(joint_names)", f"{list(model.joint_names)} first, one per q column", repr(joint_names))
    base = np.asarray(model.base_pose if base_pose is None else base_pose, float)
    if base.shape != (4, 4) or not np.isfinite(base).all():
        raise ValidationError(f"{where}(base_pose)", "a finite (4, 4) pose", repr(np.shape(base)))
    pm, data = model.pin_model, model.pin_model.createData()
    body_of: dict[int, int] = {}  # joint id -> the first body it carries (joint 0: the root body)
    for i, f in enumerate(pm.frames):
        if f.type == pin.FrameType.BODY and f.name != "universe":
            body_of.setdefault(int(f.parentJoint), i)
    top, moved = body_of[0], [body_of[j] for j in range(1, pm.njoints) if j in body_of]
    n = len(q)
    links = {pm.frames[i].name: np.empty((n, 3)) for i in moved}
    for t in range(n):
        pin.framesForwardKinematics(pm, data, model.to_pin(q[t, :dof]))
        for i in moved:
            links[pm.frames[i].name][t] = base[:3, :3] @ data.oMf[i].translation + base[:3, 3]
    root = base @ np.asarray(data.oMf[top].homogeneous)  # the root body hangs on the universe: constant
    joints = {name: q[:, k] for k, name in enumerate(joint_names[:dof])}
    joints |= {name: np.full(n, float(v)) for name, v in model.locked_values.items()}
    joints |= {name: q[:, k] for k, name in enumerate(joint_names) if k >= dof and name in model.locked_values}
    path, package_dirs = resolve(arm.spec.model)
    return PosedModel(arm.name, Path(path), model.source_format, tuple(package_dirs), np.tile(root, (n, 1, 1)), joints, links)
