"""MANO vertices -> 21 keypoints without the MANO model: the shipped rings are what the derivation gives on the
bundled take, and the keypoints behave like joints of a rigid-bone hand there (the bound quoted in the docs)."""

from __future__ import annotations

import runpy
from pathlib import Path

import numpy as np
import pytest
import trimesh
from rwsdk_readers._mano_keypoints import (
    DORSAL_VERTICES,
    JOINT_WEIGHTS,
    MANO_JOINT_NAMES,
    MEDIAPIPE_FROM_MANO,
    PALMAR_VERTICES,
    TIP_VERTICES,
    VERTEX_REGRESSOR,
    keypoints_from_mano_verts,
)
from scipy.spatial.transform import Rotation

from rwsdk.conventions import FINGERTIPS

TOOLS = Path(__file__).resolve().parents[1] / "tools"
TAKE = Path(__file__).resolve().parent / "data" / "hoi_taco" / "taco_20231104_010.npz"
BONES = [(0, 1), (1, 2), (2, 3), (3, 4)] + [
    (a, b) for f in (5, 9, 13, 17) for a, b in ((0, f), (f, f + 1), (f + 1, f + 2), (f + 2, f + 3))
]


@pytest.fixture(scope="module")
def take():
    with np.load(TAKE) as z:
        return z["right_mano_verts"].astype(np.float64), z["right_mano_faces"].astype(np.int64)


def test_shipped_regressor_is_the_derivation(take):
    tool = runpy.run_path(str(TOOLS / "derive_mano_regressor.py"))
    assert tool["derive_palm_sides"](*take) == (PALMAR_VERTICES, DORSAL_VERTICES)
    derived = tool["derive_weights"](*take)
    assert derived.keys() == JOINT_WEIGHTS.keys()
    for name, row in JOINT_WEIGHTS.items():
        assert derived[name].keys() == row.keys(), name
        np.testing.assert_allclose(list(derived[name].values()), list(row.values()), atol=2e-4, err_msg=name)


def test_regressor_shape_and_tips():
    assert VERTEX_REGRESSOR.shape == (21, 778) and np.allclose(VERTEX_REGRESSOR.sum(axis=1), 1.0)
    assert (VERTEX_REGRESSOR >= 0).all() and sorted(MEDIAPIPE_FROM_MANO) == list(range(21))
    for name, vid in TIP_VERTICES.items():
        row = VERTEX_REGRESSOR[MANO_JOINT_NAMES.index(f"{name}_tip")]
        assert row[vid] == 1.0 and np.count_nonzero(row) == 1


def test_keypoints_move_rigidly_with_the_hand(take):
    verts = take[0][:3]
    rng = np.random.default_rng(3)
    R = Rotation.random(random_state=rng).as_matrix()
    t = rng.normal(size=3)
    np.testing.assert_allclose(keypoints_from_mano_verts(verts @ R.T + t), keypoints_from_mano_verts(verts) @ R.T + t, atol=1e-12)
    np.testing.assert_array_equal(keypoints_from_mano_verts(verts)[:, FINGERTIPS], verts[:, [744, 320, 443, 554, 671]])


def test_bone_lengths_constant_and_joints_inside_the_hand(take):
    verts, faces = take
    kp = keypoints_from_mano_verts(verts)
    std = np.array([np.linalg.norm(kp[:, a] - kp[:, b], axis=-1).std() for a, b in BONES])
    assert std.max() < 6.0e-3 and np.median(std) < 1.0e-3  # measured 5.6 mm (middle MCP), median 0.4 mm
    derive = runpy.run_path(str(TOOLS / "derive_mano_regressor.py"))
    _, boundary = derive["edges"](faces)
    joints = [k for k in range(1, 21) if k not in FINGERTIPS]
    for t in range(0, len(verts), 9):
        mesh = derive["closed_mesh"](verts[t], faces, boundary)
        assert mesh.is_watertight and mesh.volume > 0
        assert mesh.contains(kp[t, joints]).all(), t
        assert trimesh.proximity.closest_point(mesh, kp[t, joints])[1].min() > 2e-4
