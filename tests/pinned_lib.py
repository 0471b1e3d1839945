"""The bundled samples' trajectories that refactors must not change (see tests/test_pinned_trajectories.py).

Three real inputs, one per embodiment kind, each through the public path a user takes
(``load_demo`` -> ``canonicalize`` -> ``retarget``):

- arm: the HOT3D capture ``tests/data/hot3d/P0003_c701bd11`` (right hand) on ``panda``;
- hand: the MediaPipe sample ``rwsdk/samples/mediapipe_right_hand`` on ``allegro-right`` (vector objective);
- humanoid: the CMU BVH ``tests/data/bvh_cmu/131_01.bvh`` on ``g1``.

``python tests/pinned_lib.py`` rewrites ``tests/data/pinned/*.npz``; do that only for a change whose effect on
these trajectories is intended, and say why in the commit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PINNED = Path(__file__).parent / "data" / "pinned"
CASES = ("panda", "allegro-right", "g1")
FIELDS = ("q", "timestamps", "ee_poses", "pos_residual", "rot_residual", "converged", "limit_violation", "self_collision")


def _demo(case: str):
    import rwsdk

    if case == "panda":
        return rwsdk.load_demo(ROOT / "tests" / "data" / "hot3d" / "P0003_c701bd11")
    if case == "allegro-right":
        return rwsdk.load_demo(ROOT / "rwsdk" / "samples" / "mediapipe_right_hand" / "right_hand_keypoints.npy")
    if case == "g1":
        return rwsdk.load_demo(ROOT / "tests" / "data" / "bvh_cmu" / "131_01.bvh")
    raise KeyError(case)


def retarget_case(case: str) -> dict[str, np.ndarray]:
    """The trajectory arrays of one pinned case, recomputed by the code under test."""
    import rwsdk

    options = {"hand": "right"} if case == "panda" else {}
    traj = rwsdk.retarget(_demo(case), case, **options)
    out = {}
    for name in FIELDS:
        value = getattr(traj, name)
        if value is not None:
            out[name] = np.asarray(value)
    return out


def write_all() -> None:
    PINNED.mkdir(parents=True, exist_ok=True)
    for case in CASES:
        np.savez_compressed(PINNED / f"{case}.npz", **retarget_case(case))
        print(f"wrote {PINNED / f'{case}.npz'}")


if __name__ == "__main__":
    write_all()
