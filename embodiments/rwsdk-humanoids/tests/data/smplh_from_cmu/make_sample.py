"""Writes 131_01_smplh_joints.npz: the CMU 131_01 BVH walk as an SMPL-H-ordered (T, 52, 3) joint array.

Run from the repository root: ``python embodiments/rwsdk-humanoids/tests/data/smplh_from_cmu/make_sample.py``.
Body joints are the BVH joints of the same anatomical point (table below); the CMU skeleton has no
per-finger joints, so each SMPL-H finger's three joints are placed at 1/3, 2/3 and 3/3 of the way from
the BVH hand joint to its finger tip joint (``LFingers`` / ``RFingers``; the thumb to ``LThumb`` /
``RThumb``). Every 4th frame is kept (120 Hz -> 30 Hz), float32, z up, metres.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rwsdk_readers.smplh import SMPLH_BODY

import rwsdk

HERE = Path(__file__).resolve().parent
BVH = HERE.parents[4] / "tests" / "data" / "bvh_cmu" / "131_01.bvh"
BODY_FROM_BVH = {
    "pelvis": "Hips", "left_hip": "LeftHip", "right_hip": "RightHip", "spine1": "lowerback", "left_knee": "LeftKnee",
    "right_knee": "RightKnee", "spine2": "Chest", "left_ankle": "LeftAnkle", "right_ankle": "RightAnkle", "spine3": "Chest2",
    "left_foot": "LeftToe", "right_foot": "RightToe", "neck": "Neck", "left_collar": "LeftCollar", "right_collar": "RightCollar",
    "head": "Head", "left_shoulder": "LeftShoulder", "right_shoulder": "RightShoulder", "left_elbow": "LeftElbow",
    "right_elbow": "RightElbow", "left_wrist": "LeftWrist", "right_wrist": "RightWrist",
}  # fmt: skip


def main() -> None:
    body = rwsdk.load_demo(BVH, reader="bvh").body
    P = body.positions[::4]
    j = lambda name: P[:, body.joint_names.index(name)]  # noqa: E731
    out = [j(BODY_FROM_BVH[n]) for n in SMPLH_BODY]
    for hand, tips, thumb in (("lhand", "LFingers", "LThumb"), ("rhand", "RFingers", "RThumb")):
        for finger in ("index", "middle", "pinky", "ring", "thumb"):
            tip = j(thumb if finger == "thumb" else tips)
            out += [j(hand) + f * (tip - j(hand)) for f in (1 / 3, 2 / 3, 1.0)]
    joints = np.stack(out, axis=1).astype(np.float32)
    np.savez_compressed(HERE / "131_01_smplh_joints.npz", joints=joints, fps=np.float64(30.000120000480002), up_axis="z")


if __name__ == "__main__":
    main()
