"""Grasp truth of a hoi_npz take from its raw arrays: mesh contact, object motion, per-part contact labels.

Nothing here goes through an estimator: the hand is the take's posed MANO mesh (``right_mano_verts``,
778 vertices per frame), the object its mesh posed by ``object_poses``. Only the vertex -> hand-part map
uses the hoi_npz reader's 21 keypoints (of frame 0, to name which bone each vertex is nearest to).

- **contact** on frame t: at least ``CONTACT_MIN_VERTS`` (20) hand vertices lie within ``CONTACT_MM`` (5 mm)
  of the object's mesh surface (unsigned closest-point distance, trimesh; the TACO roller mesh is not
  watertight, so no sign). The contact interval is the longest run of contact frames, [onset, end).
- **motion**: the object has moved when its pose differs from its first pose by more than ``MOVE_MM``
  (5 mm) in position or ``MOVE_DEG`` (5 deg; 5 mm of surface travel at 6 cm from the axis) in rotation;
  it has come to rest from the first frame after which it stays within the same bounds of its last pose.
  The motion interval is [first moved frame, rest frame).
- **grasp** = contact interval intersected with motion interval: [max(onsets), min(ends)): the hand
  touches the object and the object is away from where it rested.
- **parts in contact** per frame: a part (palm, thumb, index, middle, ring, pinky) touches when at least
  ``PART_MIN_VERTS`` (5) of its vertices are within 5 mm. Each vertex belongs to the part of its nearest
  bone of the frame-0 skeleton (palm: the five wrist -> finger-base bones; a finger: its three distal bones).
- **gesture label** on contact frames: ``finger_only`` when the palm does not touch and the thumb and one or
  two other fingers do (a precision grasp); ``whole_hand`` when the palm and at least two digits touch, or
  at least four digits do (a power grasp); anything else (out of contact, one finger alone, the palm and
  one finger) is unlabelled (-1).

Run: ``python plugins/rwsdk-grasp/tools/grasp_truth.py TAKE.npz [OUT.json]`` (prints the JSON when no OUT).
The bundled TACO take's truth is ``plugins/rwsdk-readers/tests/data/hoi_taco/grasp_truth.json``; the test
``plugins/rwsdk-grasp/tests/test_grasp_taco.py`` recomputes it.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

CONTACT_MM = 5.0
CONTACT_MIN_VERTS = 20
PART_MIN_VERTS = 5
MOVE_MM = 5.0
MOVE_DEG = 5.0
PARTS = ("palm", "thumb", "index", "middle", "ring", "pinky")
# MediaPipe-order bones (parent, child) per part
BONES = {
    "palm": ((0, 1), (0, 5), (0, 9), (0, 13), (0, 17)),
    "thumb": ((1, 2), (2, 3), (3, 4)),
    "index": ((5, 6), (6, 7), (7, 8)),
    "middle": ((9, 10), (10, 11), (11, 12)),
    "ring": ((13, 14), (14, 15), (15, 16)),
    "pinky": ((17, 18), (18, 19), (19, 20)),
}


def runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """Maximal [start, end) runs of True."""
    from rwsdk.core.runs import true_runs

    return true_runs(mask)


def vertex_parts(verts0: NDArray[np.float64], keypoints0: NDArray[np.float64]) -> NDArray[np.int64]:
    """Part index into PARTS of each vertex (V,): the part of its nearest bone segment (frame-0 skeleton)."""
    dist, owner = [], []
    for k, part in enumerate(PARTS):
        for a, b in BONES[part]:
            p, q = keypoints0[a], keypoints0[b]
            u = np.clip((verts0 - p) @ (q - p) / max(float((q - p) @ (q - p)), 1e-12), 0.0, 1.0)
            dist.append(np.linalg.norm(verts0 - (p + u[:, None] * (q - p)), axis=1))
            owner.append(k)
    return np.asarray(owner)[np.argmin(np.stack(dist), axis=0)]


def surface_distance(mesh: Any, poses: NDArray[np.float64], verts: NDArray[np.float64]) -> NDArray[np.float64]:
    """(T, V) [m] unsigned distance of each hand vertex to the posed object mesh surface."""
    import trimesh

    inv = np.linalg.inv(poses)
    local = np.einsum("tij,tvj->tvi", inv[:, :3, :3], verts) + inv[:, None, :3, 3]
    _, d, _ = trimesh.proximity.closest_point(mesh, local.reshape(-1, 3))
    return np.asarray(d).reshape(verts.shape[:2])


def moved(poses: NDArray[np.float64], ref: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(T,) the pose differs from ``ref`` (4, 4) by > MOVE_MM or > MOVE_DEG."""
    dp = np.linalg.norm(poses[:, :3, 3] - ref[:3, 3], axis=1) * 1000.0
    dr = np.degrees(Rotation.from_matrix(ref[:3, :3].T @ poses[:, :3, :3]).magnitude())
    return (dp > MOVE_MM) | (dr > MOVE_DEG)


def grasp_truth(take: str | Path, side: str = "right", object_index: int = 0) -> dict[str, Any]:
    """The truth dict of one take (see the module doc); frames index the take's frames."""
    import trimesh

    import rwsdk

    take = Path(take)
    with np.load(take, allow_pickle=False) as z:
        verts = z[f"{side}_mano_verts"].astype(float)
        poses = z["object_poses"][object_index].astype(float)
        name = str(z["object_names"][object_index])
        mesh = trimesh.load(take.parent / str(z["object_meshes"][object_index]), force="mesh")
    d = surface_distance(mesh, poses, verts)
    near = d < CONTACT_MM / 1000.0
    contact = near.sum(axis=1) >= CONTACT_MIN_VERTS
    c0, c1 = max(runs(contact), key=lambda r: r[1] - r[0])
    m = moved(poses, poses[0])
    m0 = int(np.argmax(m))
    away = np.flatnonzero(moved(poses, poses[-1]))
    m1 = int(away[-1]) + 1
    demo = rwsdk.load_demo(take)
    parts = vertex_parts(verts[0], demo.hand(side).keypoints[0])
    touching = np.stack([(near & (parts == k)).sum(axis=1) >= PART_MIN_VERTS for k in range(len(PARTS))], axis=1)
    palm, thumb, digits = touching[:, 0], touching[:, 1], touching[:, 1:].sum(axis=1)
    precision = ~palm & thumb & (digits >= 2) & (digits <= 3)
    power = (palm & (digits >= 2)) | (digits >= 4)
    labels = np.where(contact & power, 0, np.where(contact & precision, 1, -1))
    return {
        "take": take.name,
        "object": name,
        "side": side,
        "frames": len(verts),
        "method": {
            "contact_mm": CONTACT_MM,
            "contact_min_verts": CONTACT_MIN_VERTS,
            "part_min_verts": PART_MIN_VERTS,
            "move_mm": MOVE_MM,
            "move_deg": MOVE_DEG,
            "tool": "plugins/rwsdk-grasp/tools/grasp_truth.py",
        },
        "contact": [c0, c1],
        "motion": [m0, m1],
        "grasp": [max(c0, m0), min(c1, m1)],
        "contact_vertices": near.sum(axis=1).astype(int).tolist(),
        "parts": list(PARTS),
        "parts_touching": [[p for p, t in zip(PARTS, row) if t] for row in touching],
        "gesture_labels": labels.astype(int).tolist(),
        "gesture_codes": {"whole_hand": 0, "finger_only": 1, "unlabelled": -1},
    }


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) not in (1, 2):
        sys.stderr.write("usage: grasp_truth.py TAKE.npz [OUT.json]\n")
        return 2
    truth = grasp_truth(args[0])  # one key per line, per-frame lists on one line each
    text = "{\n" + ",\n".join(f" {json.dumps(k)}: {json.dumps(v)}" for k, v in truth.items()) + "\n}\n"
    if len(args) == 2:
        Path(args[1]).write_text(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
