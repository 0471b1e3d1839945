"""From file paths to a running :class:`~rwsdk_viewer.app.Viewer`: load, canonicalize, pose each robot's model."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any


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
    return Viewer(demo, trajs, [posed_model(get_embodiment(t.embodiment), t) for t in trajs], host=host, port=port)


def posed_model(embodiment: Any, trajectory: Any) -> Any:
    """``embodiment.posed_model(trajectory)``, warning (UserWarning) about trajectory columns that pose nothing:
    neither a joint of the model files nor one of the ``metadata["base_columns"]`` the root poses hold (e.g. a
    gripper the simulator composes onto an arm whose file has no fingers: not drawn)."""
    import warnings

    pm = embodiment.posed_model(trajectory)
    posed = {name for part in pm.parts for name in part.joints} | set(trajectory.metadata.get("base_columns", ()))
    missing = [n for n in trajectory.joint_names if n not in posed]
    if missing:
        files = ", ".join(part.source_path.name for part in pm.parts)
        warnings.warn(f"{embodiment.name}: joints {missing} are not in {files}; not drawn", UserWarning, stacklevel=3)
    return pm
