"""Measure the vertex -> keypoint map of :mod:`rwsdk_readers._mano_keypoints` on a take (the numbers quoted in
``docs/readers/hoi_npz.md``). Run: ``python plugins/rwsdk-readers/tools/measure_mano_keypoints.py [take.npz]``.

Printed:

- per bone, its length's mean and std over the frames [mm]: a bone is rigid, so the std bounds how much the two
  keypoints slide relative to each other as the joints turn;
- per joint, its depth below the skin [mm] (distance to the surface of the mesh closed at the wrist) and whether
  every joint lies inside that mesh on every frame;
- per joint, how it was derived from the take (``derive_mano_regressor.py``'s report): the relative rotation of the
  bones on either side and the distance between the regressed joint and the functional rotation centre.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import trimesh
from derive_mano_regressor import DEFAULT_TAKE, closed_mesh, derive_weights, edges
from numpy.typing import NDArray
from rwsdk_readers._mano_keypoints import keypoints_from_mano_verts

from rwsdk.conventions import FINGERTIPS, HAND_KEYPOINT_NAMES

CHAINS = ((1, 2, 3, 4), (5, 6, 7, 8), (9, 10, 11, 12), (13, 14, 15, 16), (17, 18, 19, 20))
BONES = tuple((a, b) for chain in CHAINS for a, b in zip((0, *chain), chain))
JOINTS = tuple(k for k in range(1, 21) if k not in FINGERTIPS)


def bone_lengths(kp: NDArray[np.float64]) -> NDArray[np.float64]:
    """(T, 20) lengths [m] of :data:`BONES` from keypoints (T, 21, 3) in MediaPipe order."""
    return np.stack([np.linalg.norm(kp[:, a] - kp[:, b], axis=-1) for a, b in BONES], axis=1)


def main(path: Path = DEFAULT_TAKE) -> None:
    with np.load(path, allow_pickle=False) as z:
        verts, faces = z["right_mano_verts"].astype(np.float64), z["right_mano_faces"].astype(np.int64)
    kp = keypoints_from_mano_verts(verts)
    names = HAND_KEYPOINT_NAMES
    lengths = bone_lengths(kp) * 1000
    print(f"{path.name}: {len(verts)} frames")
    for (a, b), length in zip(BONES, lengths.T):
        print(f"  bone {names[a]:>10} - {names[b]:<10} {length.mean():6.1f} mm  std {length.std():4.2f} mm")
    std = lengths.std(axis=0)
    print(f"  bone length std: max {std.max():.2f} mm, median {np.median(std):.2f} mm")
    _, boundary = edges(faces)
    depth, inside = [], True
    for v, p in zip(verts, kp):
        mesh = closed_mesh(v, faces, boundary)
        inside &= bool(mesh.contains(p[list(JOINTS)]).all())
        depth.append(trimesh.proximity.closest_point(mesh, p[list(JOINTS)])[1])
    depth = np.array(depth) * 1000
    print(f"  every joint inside the closed mesh on every frame: {inside}")
    for k, d in zip(JOINTS, depth.T):
        print(f"  joint {names[k]:>10}: depth below the skin min {d.min():4.1f} median {np.median(d):4.1f} mm")
    report: list[str] = []
    derive_weights(verts, faces, report)
    print("\n".join("  " + line for line in report))


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else DEFAULT_TAKE)
