"""Rigid object tracks over time."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from rwsdk.core.validation import as_array, check_poses, check_range, check_timestamps
from rwsdk.errors import ValidationError


@dataclass(frozen=True, eq=False)
class ObjectTrack:
    """One rigid object over T frames.

    Attributes:
        name: human-readable name, unique within a demo (e.g. ``"mug_white"``).
        timestamps: (T,) [s].
        poses: (T, 4, 4) object-to-frame poses; NaN allowed where ``valid`` is False.
        valid: (T,) bool.
        mesh: a path to a mesh file in the object's own frame [m], or a ``trimesh.Trimesh``,
            or None when no geometry is known.
        scale: uniform scale applied to the mesh (1.0: the mesh is already metric).
        tags: category tags, e.g. ``("mug", "container")``.
        uid: the source dataset's identifier, when it has one.
    """

    name: str
    timestamps: NDArray[np.float64]
    poses: NDArray[np.float64]
    valid: NDArray[np.bool_] | None = None
    mesh: str | Path | Any | None = None
    scale: float = 1.0
    tags: tuple[str, ...] = field(default=())
    uid: str | None = None

    def __post_init__(self) -> None:
        name = f"ObjectTrack({self.name}).%s"
        if not isinstance(self.name, str) or not self.name:
            raise ValidationError("ObjectTrack.name", "a non-empty string", repr(self.name))
        t = as_array(name % "timestamps", self.timestamps, (None,))
        check_timestamps(name % "timestamps", t)
        poses = as_array(name % "poses", self.poses, (None, 4, 4), n=len(t))
        valid = as_array(name % "valid", np.ones(len(t), bool) if self.valid is None else self.valid, (None,), bool, n=len(t))
        check_poses(name % "poses", poses, valid)
        scale = as_array(name % "scale", self.scale, ())
        check_range(name % "scale", scale.reshape(1), 1e-9, np.inf)
        if isinstance(self.mesh, Path):
            object.__setattr__(self, "mesh", str(self.mesh))
        object.__setattr__(self, "timestamps", t)
        object.__setattr__(self, "poses", poses)
        object.__setattr__(self, "valid", valid)
        object.__setattr__(self, "scale", float(scale))
        object.__setattr__(self, "tags", tuple(str(x) for x in self.tags))

    @property
    def num_frames(self) -> int:
        return len(self.timestamps)

    @property
    def positions(self) -> NDArray[np.float64]:
        """(T, 3) [m] object origin positions."""
        return self.poses[:, :3, 3]

    def load_mesh(self) -> Any:
        """The mesh as a ``trimesh.Trimesh`` scaled by ``scale`` (imports trimesh lazily)."""
        import trimesh

        if self.mesh is None:
            raise ValidationError(f"ObjectTrack({self.name}).mesh", "a mesh path or trimesh", "None")
        if isinstance(self.mesh, str):
            mesh = trimesh.load(self.mesh, force="mesh")
        else:
            # __post_init__ turns a Path into str, so anything else is a trimesh object (untyped).
            mesh = cast(Any, self.mesh).copy()
        if self.scale != 1.0:
            mesh.apply_scale(self.scale)
        return mesh
