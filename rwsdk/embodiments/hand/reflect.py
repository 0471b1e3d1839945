"""A demo reflected about its frame's x = 0 plane, hand sides kept: for captures whose hand is a mirror image.

Some captures label a hand ``right`` whose geometry is a left hand's (the ``hoi_npz`` reader notes it in
``provenance["observations"]``: the bundled TACO take is one). Either the hand mesh or the capture's world is
mirrored; a right robot hand cannot follow a left hand's curl (its fingers would bend backwards). Reflecting the
whole scene, p' = S p with S = diag(-1, 1, 1), hands and objects alike (object meshes reflected in their own
frames), turns the hand into a hand of its label and keeps every hand-object distance and contact: a reflection
is an isometry. Object rotations become S R S (proper rotations of the reflected meshes).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from rwsdk.core.demo import HOIDemo
from rwsdk.errors import ValidationError

S = np.diag([-1.0, 1.0, 1.0])


def _reflect_mesh(obj: Any) -> Any:
    from rwsdk.embodiments.hand.contact import object_mesh

    m = object_mesh(obj).copy()
    M = np.eye(4)
    M[:3, :3] = S
    m.apply_transform(M)  # trimesh flips the face winding of a reflection: normals stay outward
    return m


def reflected(demo: HOIDemo) -> HOIDemo:
    """``demo`` reflected by S = diag(-1, 1, 1) in its own frame, hand sides and labels unchanged.

    Keypoints p' = S p; object poses T' = S4 T S4 (S4 = diag(S, 1)) with each mesh reflected by S in its own
    frame, so the reflected mesh posed by T' is the reflection of the posed mesh. Hand wrist poses, MANO
    parameters, the body and the camera are dropped (their reflection is not a pose / not defined here); wrist
    frames are re-estimated from the keypoints by the retargeter. Recorded in ``provenance["conversions"]``.

    Raises:
        ValidationError: ``demo`` is not an HOIDemo.
    """
    if not isinstance(demo, HOIDemo):
        raise ValidationError("reflected(demo)", "an rwsdk.HOIDemo", type(demo).__name__)
    S4 = np.eye(4)
    S4[:3, :3] = S
    hands = tuple(
        dataclasses.replace(h, keypoints=h.keypoints @ S.T, wrist_pose=None, mano_pose=None, mano_betas=None) for h in demo.hands
    )
    objects = tuple(
        dataclasses.replace(o, poses=S4 @ o.poses @ S4, mesh=None if o.mesh is None else _reflect_mesh(o), scale=1.0)
        for o in demo.objects
    )
    prov = dict(demo.provenance)
    note = "reflected about x = 0 of the demo frame (p' = S p, S = diag(-1,1,1)); meshes reflected; sides kept"
    dropped = [n for n, v in (("body", demo.body), ("camera", demo.camera)) if v is not None]
    prov["conversions"] = [*prov.get("conversions", []), note + (f"; dropped {', '.join(dropped)}" if dropped else "")]
    return demo.replace(hands=hands, objects=objects, body=None, camera=None, provenance=prov)
