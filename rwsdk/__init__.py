"""rwsdk: cross-embodiment retargeting of human hand-object interaction.

The small public vocabulary::

    demo = rwsdk.load_demo("recording/")            # any installed reader
    canon, frame = rwsdk.canonicalize(demo)         # world -> canonical action space A
    rwsdk.save(canon, "demo.npz")                   # native, lossless, atomic
    actions = rwsdk.canonical_actions(canon)        # gripper actions (grasp estimator), hands, body, objects
    traj = rwsdk.get_embodiment("panda").retarget(actions)  # joint trajectory with residuals and flags
    traj = rwsdk.retarget(canon, "panda")           # the last two steps in one
    rwsdk.list_plugins("reader")                    # entry-point plugins

``import rwsdk`` imports numpy and scipy's rotations only; solvers and simulators load when used.
"""

from rwsdk._numba_cache import configure as _configure_numba_cache
from rwsdk._version import __version__

_configure_numba_cache()  # before any kernel compiles: a cache folder keyed by the kernels' source (stale-kernel guard)
from rwsdk.actions import CanonicalActions, canonical_actions
from rwsdk.canonical import build_canonical_frame, canonicalize, decanonicalize, lift_to_world
from rwsdk.core import (
    GESTURES,
    BodyTrack,
    Camera,
    CanonicalFrame,
    GraspAction,
    HandTrack,
    HOIDemo,
    ObjectTrack,
    RobotTrajectory,
    Segment,
)
from rwsdk.io.native import SCHEMA_VERSION, load, load_trajectory, save
from rwsdk.loading import find_reader, load_demo
from rwsdk.plugins.registry import PluginRecord, Registry, get_plugin, list_plugins
from rwsdk.retargeting import get_embodiment, retarget
from rwsdk.synthetic import generate_pick_and_place, load_sample

_LAZY = {"RobotModel": "rwsdk.kinematics", "IKOptions": "rwsdk.ik", "IKResult": "rwsdk.ik", "solve_sequence": "rwsdk.ik"}


def __getattr__(name: str):
    """Kinematics and IK names load on first use, so ``import rwsdk`` stays light."""
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'rwsdk' has no attribute {name!r}")


__all__ = [
    "GESTURES",
    "SCHEMA_VERSION",
    "BodyTrack",
    "Camera",
    "CanonicalActions",
    "CanonicalFrame",
    "GraspAction",
    "HOIDemo",
    "HandTrack",
    "IKOptions",
    "IKResult",
    "ObjectTrack",
    "PluginRecord",
    "Registry",
    "RobotModel",
    "RobotTrajectory",
    "Segment",
    "__version__",
    "build_canonical_frame",
    "canonical_actions",
    "canonicalize",
    "decanonicalize",
    "find_reader",
    "generate_pick_and_place",
    "get_embodiment",
    "get_plugin",
    "lift_to_world",
    "list_plugins",
    "load",
    "load_demo",
    "load_sample",
    "load_trajectory",
    "retarget",
    "save",
    "solve_sequence",
]
