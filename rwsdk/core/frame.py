"""The canonical frame A and rigid re-expression of a whole demo."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rwsdk.conventions import invert_pose, transform_points
from rwsdk.core.demo import Camera, HOIDemo
from rwsdk.core.validation import as_array, check_poses

CANONICAL_METHODS = (
    "approach",  # y along the mean horizontal hand->object direction over the approach phase
    "body",  # x along the lateral hips/shoulders vector, y forward
    "hand_motion",  # no object: y along the hand's mean horizontal motion
    "world_heading",  # degenerate: y along the world's horizontal +y
)


@dataclass(frozen=True, eq=False)
class CanonicalFrame:
    """The transform from the world frame to the canonical action space A.

    A has z up, y along the dominant hand->object approach (or the body's forward direction),
    x = y x z (right-handed), origin at the object's position at the first salient frame.

    Attributes:
        T_canonical_world: (4, 4), maps world points into A.
        method: which construction built it (one of :data:`CANONICAL_METHODS`).
        origin_frame: frame index whose object (or hand / body) position is the origin.
        dominant_hand: side of the hand used, or None.
        object: name of the object used, or None.
        approach_world: (3,) unit approach direction in the world frame (A's +y).
    """

    T_canonical_world: NDArray[np.float64]
    method: str
    origin_frame: int | None = None
    dominant_hand: str | None = None
    object: str | None = None
    approach_world: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        T = as_array("CanonicalFrame.T_canonical_world", self.T_canonical_world, (4, 4))
        check_poses("CanonicalFrame.T_canonical_world", T)
        object.__setattr__(self, "T_canonical_world", T)
        if self.approach_world is not None:
            object.__setattr__(self, "approach_world", as_array("CanonicalFrame.approach_world", self.approach_world, (3,)))

    @property
    def T_world_canonical(self) -> NDArray[np.float64]:
        return invert_pose(self.T_canonical_world)

    def to_dict(self) -> dict:
        return {
            "T_canonical_world": self.T_canonical_world.tolist(),
            "method": self.method,
            "origin_frame": self.origin_frame,
            "dominant_hand": self.dominant_hand,
            "object": self.object,
            "approach_world": None if self.approach_world is None else self.approach_world.tolist(),
        }


def transform_demo(
    demo: HOIDemo, T_new_old: NDArray[np.float64], frame: str, T_canonical_world: NDArray[np.float64] | None
) -> HOIDemo:
    """Re-express every pose and point of ``demo`` through the rigid transform ``T_new_old``.

    NaN on invalid frames stays NaN. Meshes live in object frames and are untouched.
    """
    T = np.asarray(T_new_old, dtype=float)
    hands = tuple(
        dataclasses.replace(
            h,
            keypoints=transform_points(T, h.keypoints),
            wrist_pose=None if h.wrist_pose is None else T @ h.wrist_pose,
        )
        for h in demo.hands
    )
    objects = tuple(dataclasses.replace(o, poses=T @ o.poses) for o in demo.objects)
    body = demo.body
    if body is not None:
        body = dataclasses.replace(
            body,
            positions=transform_points(T, body.positions),
            root_pose=None if body.root_pose is None else T @ body.root_pose,
        )
    camera = demo.camera
    if camera is not None and camera.T_world_camera is not None:
        # Camera.T_world_camera always maps camera -> the demo's current (non-camera) frame.
        camera = Camera(camera.intrinsics, T @ camera.T_world_camera, camera.width, camera.height)
    return dataclasses.replace(
        demo, hands=hands, objects=objects, body=body, camera=camera, frame=frame, T_canonical_world=T_canonical_world
    )
