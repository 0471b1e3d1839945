"""A robot model file posed frame by frame: what a simulator needs to replay an embodiment that is not a fixed-base
arm (a floating-base humanoid) kinematically.

An embodiment offers ``posed_model(trajectory) -> PosedModel``; the simulator loads ``source_path`` itself, puts
the model's root body at ``root_poses[k]``, sets ``joints`` and checks its own kinematics against ``links`` (the
embodiment's forward kinematics of a few links), so a replay shows what the embodiment computed. Every kind offers
it (a fixed-base arm too: its root is the base pose; the viewer and the exporters read it as well); a composite's
hand, a second model file, is ``attached`` to its arm's posed model.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rwsdk.errors import ValidationError


@dataclass(frozen=True, eq=False)
class PosedModel:
    """A model file and its pose over T frames (canonical frame A).

    Attributes:
        name: the embodiment's name.
        source_path: the model file (URDF or MJCF) the embodiment's kinematics were built from.
        source_format: ``"urdf"`` or ``"mjcf"``.
        package_dirs: directories ``package://`` mesh URIs resolve against.
        root_poses: (T, 4, 4) world pose of the model's root body (the URDF root link / the MJCF top body).
        joints: joint name -> (T,) values [rad or m], the model file's joint names.
        links: link (body) name -> (T, 3) [m] world positions by the embodiment's own forward kinematics.
        attached: other model files posed over the same T frames with this one (an arm + hand composite: the
            hand on the arm's flange), each a PosedModel of its own.
    """

    name: str
    source_path: Path
    source_format: str
    package_dirs: tuple[str, ...]
    root_poses: NDArray[np.float64]
    joints: dict[str, NDArray[np.float64]]
    links: dict[str, NDArray[np.float64]]
    attached: tuple[PosedModel, ...] = ()

    def __post_init__(self) -> None:
        where = f"PosedModel({self.name})"
        if self.source_format not in ("urdf", "mjcf"):
            raise ValidationError(f"{where}.source_format", "'urdf' or 'mjcf'", repr(self.source_format))
        poses = np.asarray(self.root_poses, float)
        if poses.ndim != 3 or poses.shape[1:] != (4, 4) or not np.isfinite(poses).all():
            raise ValidationError(f"{where}.root_poses", "finite (T, 4, 4) poses", str(poses.shape))
        n = len(poses)
        for kind, table, shape in (("joints", self.joints, (n,)), ("links", self.links, (n, 3))):
            for key, value in table.items():
                arr = np.asarray(value, float)
                if arr.shape != shape or not np.isfinite(arr).all():
                    raise ValidationError(f"{where}.{kind}[{key!r}]", f"finite {shape} values", str(arr.shape))
        for part in self.attached:
            if not isinstance(part, PosedModel) or part.num_frames != n:
                raise ValidationError(f"{where}.attached", f"PosedModels of {n} frames", repr(part))

    @property
    def num_frames(self) -> int:
        return len(self.root_poses)

    @property
    def parts(self) -> tuple[PosedModel, ...]:
        """This model and every attached one (depth first): each model file to load and pose."""
        return (self, *(p for a in self.attached for p in a.parts))
