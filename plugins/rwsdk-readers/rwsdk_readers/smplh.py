"""SMPL-H-ordered joint arrays (T, 52, 3) as a body source: the ``smplh_joints`` reader plugin.

Many public datasets (AMASS, GRAB, ARCTIC, OMOMO...) release SMPL-H joint positions: 22 body joints
then 15 per hand (left, then right), in the order of :data:`SMPLH_JOINT_NAMES`. The file format read
here is a ``.npz`` holding ``joints`` (T, 52, 3) [m] and a frame rate (``fps`` or ``mocap_framerate``),
with an optional ``up_axis`` (``"z"`` default, AMASS's convention, or ``"y"``: converted to z up by an
exact +90 deg rotation about x) and an optional ``object_poses`` (T, 4, 4) (the object of an HOI take), named by
``object_name``; its mesh (object frame, metres) is ``object_mesh`` (a file name in the .npz's folder) or, without
that key, ``<object_name>.obj`` beside the .npz when it exists (a mesh must be a regular file inside the folder).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.core.body import BodyTrack
from rwsdk.core.demo import HOIDemo
from rwsdk.errors import FileFormatError
from rwsdk.io.input_files import check_array_file, regular_file
from rwsdk_readers._common import check_clock

SMPLH_BODY = (
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle", "right_ankle",
    "spine3", "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head", "left_shoulder",
    "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
)  # fmt: skip
_FINGERS = ("index", "middle", "pinky", "ring", "thumb")
SMPLH_JOINT_NAMES = (
    *SMPLH_BODY,
    *(f"left_{f}{i}" for f in _FINGERS for i in (1, 2, 3)),
    *(f"right_{f}{i}" for f in _FINGERS for i in (1, 2, 3)),
)
SMPLH_PARENTS = (
    -1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19,
    *(p for _ in _FINGERS for p in (20, -1, -1)),
    *(p for _ in _FINGERS for p in (21, -1, -1)),
)  # fmt: skip
_R_ZUP_FROM_YUP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def _parents() -> tuple[int, ...]:
    """SMPL-H parents with each finger's 2nd/3rd joint under the previous one."""
    out = list(SMPLH_PARENTS)
    for k in range(22, 52):
        if out[k] == -1:
            out[k] = k - 1
    return tuple(out)


def smplh_body_track(joints: NDArray[np.float64], fps: float, *, up_axis: str = "z") -> BodyTrack:
    """A :class:`BodyTrack` (skeleton ``"smplh"``, z up) from SMPL-H joints (T, 52, 3) [m] at ``fps`` [Hz]."""
    j = np.asarray(joints, float)
    if j.ndim != 3 or j.shape[1:] != (52, 3):
        raise FileFormatError("joints", f"SMPL-H joints must be (T, 52, 3), got shape {j.shape}")
    if up_axis == "y":
        j = j @ _R_ZUP_FROM_YUP.T
    t = np.arange(len(j)) / float(fps)
    return BodyTrack(SMPLH_JOINT_NAMES, t, j, parents=_parents(), skeleton="smplh")


class SmplhJointsReader:
    """``rwsdk.readers`` plugin ``smplh_joints``: ``.npz`` with SMPL-H joints -> :class:`HOIDemo` (world)."""

    name = "smplh_joints"

    def sniff(self, path: Path) -> bool:
        """A ``.npz`` whose archive holds ``joints.npy`` of shape (T, 52, 3)."""
        try:
            path = Path(path)
            if not (path.is_file() and path.suffix == ".npz"):
                return False
            with np.load(path, allow_pickle=False) as z:
                return "joints" in z.files and z["joints"].ndim == 3 and z["joints"].shape[1:] == (52, 3)
        except (OSError, ValueError):
            return False

    def read(self, path: Path, **options: Any) -> HOIDemo:
        """Read the file (see the module docstring); no options."""
        from rwsdk.core.object import ObjectTrack

        path = Path(path)
        if options:
            raise FileFormatError(path, f"the smplh_joints reader takes no options, got {sorted(options)}")
        check_array_file(path)  # every member's claimed size within the limit, before numpy allocates
        try:
            z = dict(np.load(path, allow_pickle=False))
        except (OSError, ValueError) as exc:
            raise FileFormatError(path, f"not a readable .npz: {exc}") from None
        if "joints" not in z:
            raise FileFormatError(path, f"no 'joints' array (has {sorted(z)})")
        rate = z.get("fps", z.get("mocap_framerate"))
        if rate is None or np.ndim(rate) != 0 or not np.isfinite(rate) or float(rate) <= 0:
            raise FileFormatError(path, f"'fps' (or 'mocap_framerate') must be a positive number, got {rate!r}")
        up = str(z.get("up_axis", "z"))
        if up not in ("y", "z"):
            raise FileFormatError(path, f"'up_axis' must be 'y' or 'z', got {up!r}")
        j = z["joints"]
        if j.ndim != 3 or j.shape[1:] != (52, 3) or not np.isfinite(j).all():
            raise FileFormatError(path, f"'joints' must be finite (T, 52, 3) [m], got shape {j.shape}")
        body = smplh_body_track(j, float(rate), up_axis=up)
        clock = check_clock(path, body.timestamps, hint=f"the frame rate {float(rate):g} Hz is in frames per second")
        objects = ()
        if "object_poses" in z:
            poses = z["object_poses"] if up == "z" else _lift(z["object_poses"])
            name = str(z.get("object_name", "object"))
            mesh = _object_mesh(path, z, name)
            objects = (ObjectTrack(name=name, poses=poses, timestamps=body.timestamps, mesh=mesh),)
        conversions = (["y-up -> z-up (+90 deg about x)"] if up == "y" else []) + [
            f"frame rate {float(rate):g} Hz -> timestamps i / fps",
            clock,
        ]
        prov = {"dataset": f"SMPL-H joints ({path.name})", "conversions": conversions,
                "frame_read": f"world, {up}-up, metres", "skeleton": "smplh (22 body + 15 per hand)"}  # fmt: skip
        return HOIDemo(timestamps=body.timestamps, body=body, objects=objects, frame="world", provenance=prov)

    def describe(self) -> dict[str, str]:
        return {
            "quaternion_order": "none read: joint positions only",
            "frame": "reads a world frame, z-up (or y-up with up_axis='y', converted); writes a z-up world demo",
            "conversions": "y-up -> z-up when declared; frame rate -> timestamps",
            "options": "none",
        }


def _lift(poses: NDArray[np.float64]) -> NDArray[np.float64]:
    T = np.eye(4)
    T[:3, :3] = _R_ZUP_FROM_YUP
    return T @ poses


def _object_mesh(path: Path, z: dict, name: str) -> str | None:
    """The object's mesh file: ``object_mesh`` (required to exist) or ``<name>.obj`` beside ``path`` (if it exists);
    either must resolve inside ``path``'s folder and be a regular file."""
    given = "object_mesh" in z
    rel = str(z["object_mesh"]) if given else f"{name}.obj"
    folder = path.parent.resolve()
    candidate = (folder / rel).resolve()
    if not candidate.is_relative_to(folder):
        raise FileFormatError(path, f"object_mesh {rel!r} is outside the file's folder")
    if not given and not candidate.exists():
        return None
    regular_file(candidate)
    return str(candidate)
