"""The ``hand_mirror`` augmenter: a demo reflected about the canonical x = 0 plane, left and right swapped."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from rwsdk.core.demo import HOIDemo, Segment
from rwsdk.errors import ValidationError
from rwsdk_augment.check import AugmentationRejected
from rwsdk_augment.geometry import S, mirror_poses, twist_about_z

OTHER_SIDE = {"left": "right", "right": "left"}


def screw_about_z(demo: HOIDemo) -> float:
    """Largest |twist about z| [rad] of any hand wrist or object over the demo (relative to its first valid frame)."""
    worst = 0.0
    tracks = [h.wrist_pose for h in demo.hands if h.wrist_pose is not None] + [o.poses for o in demo.objects]
    for T in tracks:
        tw = twist_about_z(T[:, :3, :3])
        if np.isfinite(tw).any():
            worst = max(worst, float(np.nanmax(np.abs(tw))))
    return worst


def _mirror_mesh(mesh: Any) -> Any:
    """The object's mesh reflected by S in its own frame (a file path is loaded with trimesh)."""
    if mesh is None:
        return None
    import trimesh

    m = mesh.copy() if isinstance(mesh, trimesh.Trimesh) else trimesh.load(mesh, force="mesh")
    M = np.eye(4)
    M[:3, :3] = S
    m.apply_transform(M)  # trimesh flips the face winding of a reflection
    return m


class HandMirror:
    """``augment(demo, screw_threshold=0.5)`` -> ``[mirrored demo]``.

    Positions p' = S p with S = diag(-1, 1, 1); hand wrist rotations R' = S R S R_y(pi), object rotations
    R' = S R S (object meshes reflected by S, so hand and object are mirrored about the same plane and their
    relative placement is the mirror image); keypoints mirrored point-wise; hand sides and segment hands swapped.
    MANO parameters and the body track are dropped (their mirror is not defined here) and that is recorded in
    ``provenance["conversions"]``; the camera is dropped too (images are not mirrored).

    Raises:
        ValidationError: the demo is not in the canonical frame (the mirror plane is canonical x = 0).
        AugmentationRejected: a wrist or object twists more than ``screw_threshold`` [rad] about z: mirroring
            would reverse the screw sense of the task.
    """

    name = "hand_mirror"
    # the demo it makes is for arms only: a one-sided hand (or arm + hand) cannot take the swapped side, and the
    # body track it drops is what a humanoid follows (rwsdk run skips it for the other kinds, saying so)
    embodiment_kinds = frozenset({"arm"})

    def augment(self, demo: Any, screw_threshold: float = 0.5, **options: Any) -> list[HOIDemo]:
        from rwsdk.actions import CanonicalActions

        if isinstance(demo, CanonicalActions):  # the mirror needs no grasp: the demo's tracks and segments only
            demo = demo.demo
        if demo.frame != "canonical":
            raise ValidationError(
                "hand_mirror.demo.frame", "'canonical' (mirror plane x = 0 of the canonical frame)", repr(demo.frame)
            )
        if options:
            raise ValidationError("hand_mirror.options", "screw_threshold only", str(sorted(options)))
        screw = screw_about_z(demo)
        if screw > screw_threshold:
            raise AugmentationRejected(self.name, f"screw about z {screw:.3f} rad > threshold {screw_threshold:.3f} rad")
        notes = ["hand_mirror: p' = S p, S = diag(-1,1,1); hand R' = S R S R_y(pi); object R' = S R S, mesh reflected"]
        hands = []
        for h in demo.hands:
            wrist = None if h.wrist_pose is None else mirror_poses(h.wrist_pose, hand=True)
            if h.mano_pose is not None:
                notes.append(f"hand_mirror: MANO parameters of the {h.side} hand dropped")
            hands.append(
                dataclasses.replace(
                    h, side=OTHER_SIDE[h.side], keypoints=h.keypoints @ S.T, wrist_pose=wrist, mano_pose=None, mano_betas=None
                )
            )
        objects = [
            dataclasses.replace(o, poses=mirror_poses(o.poses, hand=False), mesh=_mirror_mesh(o.mesh)) for o in demo.objects
        ]
        segments = [
            Segment(s.label, s.start, s.end, None if s.hand is None else OTHER_SIDE[s.hand], s.object) for s in demo.segments
        ]
        if demo.body is not None:
            notes.append("hand_mirror: body track dropped")
        if demo.camera is not None:
            notes.append("hand_mirror: camera dropped (images are not mirrored)")
        prov = dict(demo.provenance)
        cf = prov.get("canonical_frame")
        if isinstance(cf, dict) and cf.get("dominant_hand") in OTHER_SIDE:
            prov["canonical_frame"] = {**cf, "dominant_hand": OTHER_SIDE[cf["dominant_hand"]]}
        prov["conversions"] = [*prov.get("conversions", []), *notes]
        prov["augmentation"] = [*prov.get("augmentation", []), {"name": self.name, "screw_about_z_rad": screw}]
        return [
            demo.replace(
                hands=tuple(hands), objects=tuple(objects), segments=tuple(segments), body=None, camera=None, provenance=prov
            )
        ]
