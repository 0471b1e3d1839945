"""Gesture labels from hand-object mesh contact, and the gesture classifier scored against them.

The shipped classifier's prototypes are labelled by a hand-shape threshold rule; scoring it on frames
labelled by that same rule says nothing about grasps. Here a frame's label comes from *which parts of the
hand touch the object*, computed from a ``hoi_npz`` take's posed MANO mesh (``{side}_mano_verts``, 778
vertices per frame) and the object's posed mesh, not from the hand's shape features.

The rule (fixed before scoring; constants below):

- a vertex **touches** when it lies within ``CONTACT_MM`` (5 mm) of the object's mesh surface (unsigned
  closest point on the triangles, trimesh: meshes need not be watertight);
- a **contact frame** has at least ``CONTACT_MIN_VERTS`` (20) touching vertices (the grasp truth's contact
  test, ``tools/grasp_truth.py``); other frames are ``none``;
- each vertex belongs to the **segment** of its nearest bone on the first valid frame's 21-keypoint skeleton
  (from the reader): ``palm`` (the five wrist -> finger-base bones), and per digit its ``distal`` segment (the
  last bone, to the tip) and its ``proximal`` segment (the other two bones); a segment touches when at least
  ``SEGMENT_MIN_VERTS`` (5) of its vertices do;
- ``whole_hand`` (power grasp): the palm touches, or the distal segments of at least 4 digits do;
- ``finger_only`` (precision grasp): the palm does not touch, no segment of the ring or little finger
  touches, the thumb's distal segment touches and so does the index's or the middle finger's;
- ``other``: a contact frame that is neither (one finger alone, thumb and ring, ...); not scored.

Only ``whole_hand`` and ``finger_only`` frames are scored: the confusion matrix has one row per label and one
column per predicted class (rows sum to the label counts). Frames whose hand is invalid are ``invalid``.

Run ``python -m rwsdk_grasp.contact_labels TAKE.npz [--side right] [--object NAME] [--json OUT.json]``.
A take given as ``{side}_joints`` (no mesh) cannot be labelled this way: a ``FileFormatError`` says so.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.core import GESTURES
from rwsdk.errors import FileFormatError, ValidationError

CONTACT_MM = 5.0
CONTACT_MIN_VERTS = 20
SEGMENT_MIN_VERTS = 5
POWER_MIN_DISTAL = 4
DIGITS = ("thumb", "index", "middle", "ring", "pinky")
# MediaPipe-order bones (parent, child) of each segment
BONES: dict[str, tuple[tuple[int, int], ...]] = {
    "palm": ((0, 1), (0, 5), (0, 9), (0, 13), (0, 17)),
    **{f"{d}_proximal": ((b, b + 1), (b + 1, b + 2)) for d, b in zip(DIGITS, (1, 5, 9, 13, 17))},
    **{f"{d}_distal": ((b + 2, b + 3),) for d, b in zip(DIGITS, (1, 5, 9, 13, 17))},
}
SEGMENTS: tuple[str, ...] = tuple(BONES)
# label codes: GESTURES' codes for the scored labels, negative for the rest
LABELS: dict[str, int] = {
    "whole_hand": GESTURES.index("whole_hand"),
    "finger_only": GESTURES.index("finger_only"),
    "other": -1,
    "none": -2,
    "invalid": -3,
}


@dataclass(frozen=True)
class ContactLabels:
    """Per-frame contact labels of one hand against one object.

    Attributes:
        labels: (T,) codes, ``LABELS`` (0 whole_hand, 1 finger_only, -1 other, -2 none, -3 invalid).
        touching: (T, len(SEGMENTS)) which segments touch.
        contact_vertices: (T,) vertices within ``CONTACT_MM`` of the surface (-1 on invalid frames).
        side, object: the hand and the object's name.
    """

    labels: NDArray[np.int64]
    touching: NDArray[np.bool_]
    contact_vertices: NDArray[np.int64]
    side: str
    object: str

    def counts(self) -> dict[str, int]:
        """Frames per label name."""
        return {name: int((self.labels == code).sum()) for name, code in LABELS.items()}


def vertex_segments(verts0: NDArray[np.float64], keypoints0: NDArray[np.float64]) -> NDArray[np.int64]:
    """Segment index into ``SEGMENTS`` of each vertex: verts0 (V, 3), keypoints0 (21, 3) [m] -> (V,)."""
    dist, owner = [], []
    for k, seg in enumerate(SEGMENTS):
        for a, b in BONES[seg]:
            p, q = keypoints0[a], keypoints0[b]
            u = np.clip((verts0 - p) @ (q - p) / max(float((q - p) @ (q - p)), 1e-12), 0.0, 1.0)
            dist.append(np.linalg.norm(verts0 - (p + u[:, None] * (q - p)), axis=1))
            owner.append(k)
    return np.asarray(owner)[np.argmin(np.stack(dist), axis=0)]


def label_touching(touching: NDArray[np.bool_], contact: NDArray[np.bool_]) -> NDArray[np.int64]:
    """The rule of the module doc: touching (T, len(SEGMENTS)), contact (T,) -> (T,) label codes."""
    col = {s: touching[:, k] for k, s in enumerate(SEGMENTS)}
    distal = np.stack([col[f"{d}_distal"] for d in DIGITS], axis=1)
    power = col["palm"] | (distal.sum(axis=1) >= POWER_MIN_DISTAL)
    ring_pinky = col["ring_proximal"] | col["ring_distal"] | col["pinky_proximal"] | col["pinky_distal"]
    precision = ~col["palm"] & ~ring_pinky & col["thumb_distal"] & (col["index_distal"] | col["middle_distal"])
    out = np.where(power, LABELS["whole_hand"], np.where(precision, LABELS["finger_only"], LABELS["other"]))
    return np.where(contact, out, LABELS["none"]).astype(np.int64)


def contact_labels(take: str | Path, side: str = "right", object: str | None = None) -> ContactLabels:
    """Label every frame of a ``hoi_npz`` take with ``{side}_mano_verts`` by mesh contact (module doc).

    ``object``: the object's name (default: the take's only object).

    Raises:
        FileFormatError: no ``{side}_mano_verts`` in the take (a joints-only take has no hand surface).
        ValidationError: no such hand or object, the object has no mesh, or the take has several objects
            and none is named.
    """
    import trimesh  # a declared dependency, imported on first use (it is slow to import)

    import rwsdk

    take = Path(take)
    demo = rwsdk.load_demo(take, reader="hoi_npz")
    sides = [h.side for h in demo.hands]
    if side not in sides:
        raise ValidationError("contact_labels.side", f"a hand of the take ({sides})", repr(side))
    names = [o.name for o in demo.objects]
    if object is None and len(names) != 1:
        raise ValidationError("contact_labels.object", f"one of {names} (the take has {len(names)} objects)", "None")
    if object is not None and object not in names:
        raise ValidationError("contact_labels.object", f"one of {names}", repr(object))
    obj = demo.objects[names.index(object if object is not None else names[0])]
    mesh = obj.load_mesh()
    key = f"{side}_mano_verts"
    with np.load(take, allow_pickle=False) as z:
        if key not in z.files:
            raise FileFormatError(
                take, f"{key}: missing; contact labels need the hand's mesh vertices (the take has {sorted(z.files)})"
            )
        raw = np.asarray(z[key], dtype=float)
        raw_pose0 = np.asarray(z["object_poses"][names.index(obj.name)][0], dtype=float)
    hand = demo.hand(side)
    # the reader turns the capture's world z-up; the same rotation, read off the object's first pose, moves the vertices
    R = obj.poses[0][:3, :3] @ raw_pose0[:3, :3].T
    verts = raw @ R.T
    valid = hand.valid & np.isfinite(verts).all(axis=(1, 2)) & np.isfinite(obj.poses).all(axis=(1, 2))
    if not valid.any():
        raise ValidationError(f"contact_labels({take.name}).{side}", "at least one valid frame", "none")
    first = int(np.argmax(valid))
    segments = vertex_segments(verts[first], hand.keypoints[first])
    near = np.zeros(verts.shape[:2], dtype=bool)
    inv = np.linalg.inv(obj.poses[valid])
    local = np.einsum("tij,tvj->tvi", inv[:, :3, :3], verts[valid]) + inv[:, None, :3, 3]
    _, d, _ = trimesh.proximity.closest_point(mesh, local.reshape(-1, 3))
    near[valid] = np.asarray(d).reshape(local.shape[:2]) < CONTACT_MM / 1000.0
    touching = np.stack([(near & (segments == k)).sum(axis=1) >= SEGMENT_MIN_VERTS for k in range(len(SEGMENTS))], axis=1)
    n_near = near.sum(axis=1)
    labels = label_touching(touching, n_near >= CONTACT_MIN_VERTS)
    labels[~valid] = LABELS["invalid"]
    return ContactLabels(
        labels=labels,
        touching=touching & valid[:, None],
        contact_vertices=np.where(valid, n_near, -1).astype(np.int64),
        side=side,
        object=obj.name,
    )


def confusion(labels: NDArray[np.int64], predicted: NDArray[np.int64]) -> NDArray[np.int64]:
    """(len(GESTURES), len(GESTURES)) counts on the scored frames (labels >= 0): rows truth, columns predicted.

    Frames the classifier leaves without a class (predicted -1) are not in it; :func:`evaluate` counts them.
    """
    labels, predicted = np.asarray(labels), np.asarray(predicted)
    if labels.shape != predicted.shape:
        raise ValidationError("confusion.predicted", f"shape {labels.shape} like the labels", f"shape {predicted.shape}")
    m = (labels >= 0) & (predicted >= 0)
    C = np.zeros((len(GESTURES), len(GESTURES)), dtype=np.int64)
    np.add.at(C, (labels[m], predicted[m]), 1)
    return C


def evaluate(take: str | Path, side: str = "right", object: str | None = None, classifier: Any = None) -> dict[str, Any]:
    """Contact labels of a take and the classifier's per-frame classes (before hysteresis) on the same frames.

    ``classifier``: a :class:`rwsdk_grasp.GestureClassifier` (default: the shipped prototypes). Returns a
    JSON-ready dict: the rule's constants, label counts, the confusion matrix (rows = truth, columns = predicted,
    in ``GESTURES`` order), frames scored and unclassified, per-frame labels, predictions and finger-only votes.
    """
    import rwsdk
    from rwsdk_grasp.classifier import GestureClassifier
    from rwsdk_grasp.features import hand_features

    cl = contact_labels(take, side=side, object=object)
    clf = GestureClassifier.from_prototypes() if classifier is None else classifier
    keypoints = rwsdk.load_demo(Path(take), reader="hoi_npz").hand(side).keypoints
    feats = hand_features(keypoints)
    predicted, votes = clf.predict(feats), clf.vote(feats)
    C = confusion(cl.labels, predicted)
    scored = cl.labels >= 0
    by_label = {
        name: np.bincount(predicted[(cl.labels == code) & (predicted >= 0)], minlength=len(GESTURES)).tolist()
        for name, code in LABELS.items()
    }
    return {
        "take": Path(take).name,
        "side": side,
        "object": cl.object,
        "frames": len(cl.labels),
        "rule": {
            "contact_mm": CONTACT_MM,
            "contact_min_verts": CONTACT_MIN_VERTS,
            "segment_min_verts": SEGMENT_MIN_VERTS,
            "power_min_distal": POWER_MIN_DISTAL,
        },
        "counts": cl.counts(),
        "classes": list(GESTURES),
        "confusion": C.tolist(),
        "scored": int(C.sum()),
        "unclassified": int((scored & (predicted < 0)).sum()),
        "predicted_by_label": by_label,
        "labels": cl.labels.tolist(),
        "predicted": predicted.tolist(),
        "finger_only_vote": [None if np.isnan(v) else round(float(v), 3) for v in votes],
        "segments_touching": [[s for s, t in zip(SEGMENTS, row) if t] for row in cl.touching],
    }


def markdown(report: dict[str, Any]) -> str:
    """The confusion matrix of :func:`evaluate`'s report as a markdown table, with the label counts."""
    classes, C, counts = report["classes"], report["confusion"], report["counts"]
    lines = ["| truth \\ predicted | " + " | ".join(classes) + " |", "|---|" + "---|" * len(classes)]
    lines += [f"| {c} ({sum(row)} frames) | " + " | ".join(str(v) for v in row) + " |" for c, row in zip(classes, C)]
    rest = ", ".join(f"{k} {v}" for k, v in counts.items() if k not in classes)
    head = f"{report['take']} ({report['side']} hand, {report['object']})"
    return "\n".join(lines) + f"\n\n{head}: scored {report['scored']} of {report['frames']} frames; not scored: {rest}\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m rwsdk_grasp.contact_labels", description=__doc__.splitlines()[0])
    p.add_argument("take", help="a hoi_npz take with {side}_mano_verts and an object mesh")
    p.add_argument("--side", default="right")
    p.add_argument("--object", default=None)
    p.add_argument("--json", default=None, help="write the full report here")
    a = p.parse_args(argv)
    report = evaluate(a.take, side=a.side, object=a.object)
    if a.json:
        Path(a.json).write_text(json.dumps(report) + "\n")
    sys.stdout.write(markdown(report))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
