"""Whole-body joint tracks over time."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rwsdk.core.validation import as_array, check_finite, check_poses, check_timestamps
from rwsdk.errors import ValidationError


@dataclass(frozen=True, eq=False)
class BodyTrack:
    """A human body skeleton over T frames.

    Attributes:
        joint_names: J names, unique (SMPL-H order when the source has it).
        timestamps: (T,) [s].
        positions: (T, J, 3) [m] joint positions in the demo's frame.
        parents: optional J parent indices (-1 for the root) describing the skeleton.
        root_pose: optional (T, 4, 4) pose of the root joint.
        valid: (T,) bool.
        skeleton: name of the joint convention, e.g. ``"smplh"`` or ``"bvh:cmu"``.
    """

    joint_names: tuple[str, ...]
    timestamps: NDArray[np.float64]
    positions: NDArray[np.float64]
    parents: tuple[int, ...] | None = None
    root_pose: NDArray[np.float64] | None = None
    valid: NDArray[np.bool_] | None = None
    skeleton: str = "unknown"

    def __post_init__(self) -> None:
        names = tuple(str(n) for n in self.joint_names)
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise ValidationError("BodyTrack.joint_names", "unique names", f"duplicates {dup}")
        t = as_array("BodyTrack.timestamps", self.timestamps, (None,))
        check_timestamps("BodyTrack.timestamps", t)
        pos = as_array("BodyTrack.positions", self.positions, (None, len(names), 3), n=len(t))
        valid = as_array("BodyTrack.valid", np.ones(len(t), bool) if self.valid is None else self.valid, (None,), bool, n=len(t))
        check_finite("BodyTrack.positions", pos, valid)
        if self.parents is not None:
            parents = tuple(int(p) for p in self.parents)
            if len(parents) != len(names) or any(p < -1 or p >= len(names) for p in parents):
                raise ValidationError("BodyTrack.parents", f"{len(names)} indices in [-1, {len(names) - 1}]", repr(parents))
            object.__setattr__(self, "parents", parents)
        if self.root_pose is not None:
            rp = as_array("BodyTrack.root_pose", self.root_pose, (None, 4, 4), n=len(t))
            check_poses("BodyTrack.root_pose", rp, valid)
            object.__setattr__(self, "root_pose", rp)
        object.__setattr__(self, "joint_names", names)
        object.__setattr__(self, "timestamps", t)
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "valid", valid)

    @property
    def num_frames(self) -> int:
        return len(self.timestamps)

    def joint(self, name: str) -> NDArray[np.float64]:
        """(T, 3) positions of one joint by name."""
        if name not in self.joint_names:
            raise ValidationError("BodyTrack.joint_names", f"a joint named {name!r}", f"{list(self.joint_names)}")
        return self.positions[:, self.joint_names.index(name)]
