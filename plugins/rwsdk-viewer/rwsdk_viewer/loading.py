"""From file paths to a running :class:`~rwsdk_viewer.app.Viewer`: load, canonicalize, pose each robot's model."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Any

LOG = logging.getLogger("rwsdk_viewer")


def _load_path(path: Path, reader: str | None) -> tuple[Any, Any]:
    """(demo or None, trajectory or None) from ``path``: a native trajectory file, or any demo a reader loads."""
    from rwsdk.core import RobotTrajectory
    from rwsdk.io.native import load
    from rwsdk.loading import load_demo

    if path.suffix == ".npz" and reader is None:
        obj = load(path)
        return (None, obj) if isinstance(obj, RobotTrajectory) else (obj, None)
    return load_demo(path, reader=reader), None


def open_viewer(path: str | Path, trajectories: Sequence[str | Path] = (), *, reader: str | None = None,
                host: str = "127.0.0.1", port: int = 8080) -> Any:  # fmt: skip
    """A Viewer of the demo at ``path`` (canonicalized, as the trajectories are) and the trajectory files.

    ``path`` may itself be a trajectory file (then it is shown alone, with the others). Each trajectory's robot
    is drawn from ``rwsdk.get_embodiment(traj.embodiment).posed_model(traj)`` (every kind offers it: arms, hands,
    humanoids, composites); a demo alone (a BVH body, a hand recording) opens with no robot.

    Raises:
        FileFormatError, SchemaVersionError (unreadable files), PluginNotFoundError (unknown embodiment),
        ValidationError (nothing to show; a trajectory its embodiment cannot pose).
    """
    from rwsdk.canonical import canonicalize
    from rwsdk.io.native import load_trajectory
    from rwsdk.retargeting import get_embodiment
    from rwsdk_viewer.app import Viewer

    demo, first = _load_path(Path(path), reader)
    if demo is not None and demo.frame != "canonical":
        demo = canonicalize(demo)[0]
    trajs = ([first] if first is not None else []) + [load_trajectory(Path(p)) for p in trajectories]
    embodiments = [get_embodiment(t.embodiment) for t in trajs]
    visuals = [robot_visual(e, t) for e, t in zip(embodiments, trajs)]
    return Viewer(demo, trajs, [v.posed for v in visuals], host=host, port=port, visuals=visuals)


def composed_gripper(embodiment: Any, trajectory: Any) -> Any:
    """(flange frame, GripperVisual) of an arm whose gripper the simulator composes (not in the model file, an
    MJCF named by ``[gripper].source``), or None (no such gripper, or its file is not installed: logged)."""
    spec = getattr(embodiment, "spec", None)
    gripper = getattr(spec, "gripper", None)
    if gripper is None or gripper.in_model:
        return None
    try:
        from rwsdk_mujoco import gripper_file

        from rwsdk_viewer.gripper_visual import GripperVisual
    except ModuleNotFoundError as exc:
        LOG.warning("%s: the %s is not drawn (%s)", embodiment.name, gripper.name, exc)
        return None
    if gripper_file(gripper) is None:
        LOG.warning("%s: the %s is not drawn (no MJCF file for %r)", embodiment.name, gripper.name, gripper.source)
        return None
    names = list(trajectory.joint_names)
    columns = {j: trajectory.q[:, names.index(j)] for j in gripper.joints if j in names}
    if len(columns) != len(gripper.joints):
        LOG.warning("%s: the %s is not drawn (the trajectory has no %s column)", embodiment.name, gripper.name, gripper.joints)
        return None
    return embodiment.model.ee_frame, GripperVisual(gripper, columns)


def tcp_definition(embodiment: Any) -> tuple[str, Any] | None:
    """(flange frame, (4, 4) TCP offset [m]) the trajectory's ``ee_poses`` and ``targets`` refer to: an arm's own;
    an arm + hand composite's is its arm's (``ee_poses`` are the arm TCP, ``flange @ arm.spec.tcp``; the palm sits at
    ``flange @ mount``); None for the other kinds (a hand's ``ee_poses`` are its palm, a humanoid has none)."""
    from rwsdk.embodiments.arm.embodiment import ArmEmbodiment
    from rwsdk.embodiments.composite.embodiment import ArmHandEmbodiment

    arm = embodiment.arm if isinstance(embodiment, ArmHandEmbodiment) else embodiment
    if not isinstance(arm, ArmEmbodiment):
        return None
    return arm.model.ee_frame, arm.model.tcp_offset


def robot_visual(embodiment: Any, trajectory: Any) -> Any:
    """The :class:`~rwsdk_viewer.robot_visual.RobotVisual` of ``trajectory``: its posed model (:func:`posed_model`),
    with a composed gripper mounted on the flange (:func:`composed_gripper`) and its TCP definition
    (:func:`tcp_definition`)."""
    from rwsdk_viewer.robot_visual import RobotVisual

    gripper = composed_gripper(embodiment, trajectory)
    pm = posed_model(embodiment, trajectory, drawn=set(gripper[1].joints) if gripper else set())
    return RobotVisual(pm, gripper, tcp=tcp_definition(embodiment))


def posed_model(embodiment: Any, trajectory: Any, drawn: frozenset[str] | set[str] = frozenset()) -> Any:
    """``embodiment.posed_model(trajectory)``, logging (logger ``rwsdk_viewer``, WARNING) the trajectory columns
    that pose nothing: neither a joint of the model files, one of ``drawn`` (a composed gripper's) nor one of the
    ``metadata["base_columns"]`` the root poses hold."""
    pm = embodiment.posed_model(trajectory)
    posed = {name for part in pm.parts for name in part.joints} | set(trajectory.metadata.get("base_columns", ())) | drawn
    missing = [n for n in trajectory.joint_names if n not in posed]
    if missing:
        files = ", ".join(part.source_path.name for part in pm.parts)
        LOG.warning("%s: joints %s are not in %s; not drawn", embodiment.name, missing, files)
    return pm
