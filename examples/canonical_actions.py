"""The canonical-actions stage on the bundled real HOT3D capture: estimate once, retarget to two arms and a hand.

    python examples/canonical_actions.py
"""

from __future__ import annotations

from pathlib import Path

import rwsdk

CAPTURE = Path(__file__).resolve().parents[1] / "tests" / "data" / "hot3d" / "P0003_c701bd11"


def main() -> None:
    demo = rwsdk.load_demo(CAPTURE)
    actions = rwsdk.canonical_actions(demo, hands=["right"])  # canonicalize + the robowheel_grasp estimator, once
    stage = actions.provenance["grasp_estimators"]["right"]
    print(f"gripper actions of the right hand by {stage['name']} ({stage['distribution']} {stage['version']})")
    for name in ("panda", "ur5e"):
        traj = rwsdk.get_embodiment(name).retarget(actions, hand="right")
        print(f"{name}: {int(traj.converged.sum())}/{traj.num_frames} frames converged")
    hand = rwsdk.get_embodiment("allegro-right").retarget(actions)  # hand keypoints: no estimator involved
    print(f"allegro-right: {hand.num_frames} frames, {len(hand.joint_names)} joints")


if __name__ == "__main__":
    main()
