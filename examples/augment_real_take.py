"""Augmentation on the bundled real takes: holds from the canonical actions, each output checked by a physics replay.

    python examples/augment_real_take.py

TACO (a right hand picks up a roller): the grasp estimator finds the hold, the trajectory augmenter moves the roller
and remaps the hand (pre-grasp, hold, post-release), and every output is replayed on iiwa7 in MuJoCo with the mesh
grasp site; only the replays that carry the roller are kept. HOT3D (two hands, nothing lifted): the trajectory
augmenter is refused with what the estimator found, and the two-hand capture is mirrored instead.
"""

from __future__ import annotations

import warnings
from pathlib import Path

from rwsdk_augment import AugmentationRejected, replay_outcomes

import rwsdk

ROOT = Path(__file__).resolve().parents[1]
TACO = ROOT / "plugins" / "rwsdk-readers" / "tests" / "data" / "hoi_taco" / "taco_20231104_010.npz"
HOT3D = ROOT / "tests" / "data" / "hot3d" / "P0003_c701bd11"


def main() -> None:
    warnings.simplefilter("ignore", UserWarning)  # the estimator's palm-normal note on TACO
    taco = rwsdk.canonicalize(rwsdk.load_demo(TACO))[0]
    actions = rwsdk.canonical_actions(taco, hands=["right"])  # the grasp estimator, once
    holds = [(s.start, s.end) for s in actions.grasps["right"].segments if s.label == "hold"]
    print(f"TACO: hold segments from robowheel_grasp {holds}")
    moved = rwsdk.get_plugin("augmenter", "trajectory").augment(actions, count=2, seed=0)
    outcomes = replay_outcomes(
        moved, "iiwa7", mode="physics", retarget_options={"retime": True, "estimator_options": {"grasp_site": True}},
        replay_options={"hold_rot_tol": 0.3},
    )  # fmt: skip
    for o in outcomes:
        rec = o.demo.provenance["augmentation"][-1]
        print(f"  draw {rec['index']} (dxy {rec['dxy_m'][0]:+.3f} {rec['dxy_m'][1]:+.3f} m, yaw {rec['yaw_rad']:+.2f} rad): "
              f"{'kept' if o.kept else 'dropped: ' + o.reason}")  # fmt: skip
    hot3d = rwsdk.canonicalize(rwsdk.load_demo(HOT3D))[0]
    try:
        rwsdk.get_plugin("augmenter", "trajectory").augment(hot3d)
    except AugmentationRejected as exc:
        print(f"HOT3D: trajectory refused: {exc.reason}")
    (mirrored,) = rwsdk.get_plugin("augmenter", "hand_mirror").augment(hot3d)
    print(f"HOT3D mirrored: hands {[h.side for h in hot3d.hands]} -> {[h.side for h in mirrored.hands]} (swapped tracks)")


if __name__ == "__main__":
    main()
