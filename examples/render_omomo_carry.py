"""Render a whole-body carry on a humanoid with the carried box: the OMOMO take of ``../shared/data/body_omomo``
(a person lifts a 0.47 m box with both hands and carries it ~2.2 m) retargeted to G1, replayed kinematically in
MuJoCo with the trajectory's objects (``RobotTrajectory.objects``) as mocap bodies, two frames (lift, carry) from
the scene's two cameras written to one PNG.

The OMOMO take's own terms are not verified, so it is read from where it lies and never copied into the project;
only the rendered image is kept (docs/embodiments/img/). The box mesh is the one beside the take (``largebox.obj``;
the smplh_joints reader also finds it there).

Also prints, over the frames where the human's wrists are on the box, the median distance from the midpoint of the
robot's wrists to the box centre (and the human's), the number the humanoid object retargeting is judged by.

Run: MUJOCO_GL=egl .venv/bin/python examples/render_omomo_carry.py [TAKE_DIR] [OUT.png] [--robot g1]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported (offscreen rendering)

import numpy as np

import rwsdk

REPO = Path(__file__).resolve().parents[1]
TAKE = REPO.parent / "shared" / "data" / "body_omomo"
FRAMES = (100, 160)  # the box being lifted (z 0.5 m), the box carried (z 1.3 m); 222 frames at 30 fps
WIDTH, HEIGHT = 480, 360


def load_take(folder: Path) -> rwsdk.HOIDemo:
    """The take with its box mesh attached, canonical frame."""
    demo = rwsdk.load_demo(next(folder.glob("*.npz")), reader="smplh_joints")
    box = demo.objects[0]
    mesh = folder / f"{box.name}.obj"
    demo = demo.replace(objects=(dataclasses.replace(box, mesh=str(mesh)),))
    return rwsdk.canonicalize(demo)[0]


def wrist_distances(emb, traj, demo) -> dict[str, float]:
    """Median distance [m] from the wrists' midpoint to the box centre, robot and human, on the frames where both
    human wrists are within 0.4 m of the box centre (the box is held)."""
    import pinocchio as pin

    from rwsdk.embodiments.humanoid.model import configurations

    hm = emb.model
    points = {p.human: p for p in emb.spec.body_map}
    qs = configurations(hm, np.asarray(traj.q, float))
    robot = np.empty((len(qs), 2, 3))
    for k, q in enumerate(qs):
        pin.framesForwardKinematics(hm.model, hm.data, q)
        for i, side in enumerate(("left", "right")):
            p = points[f"{side}_wrist"]
            robot[k, i] = hm.data.oMf[hm.model.getFrameId(p.link)].act(np.asarray(p.offset, float))
    human = np.stack([demo.body.joint(f"{s}_wrist") for s in ("left", "right")], axis=1)
    box, human_box = traj.objects[0].poses[:, :3, 3], demo.objects[0].poses[:, :3, 3]
    held = (np.linalg.norm(human - human_box[:, None], axis=2) < 0.4).all(axis=1)
    return {
        "held_frames": int(held.sum()),
        "robot_wrists_to_box_median_m": float(np.median(np.linalg.norm(robot.mean(1) - box, axis=1)[held])),
        "human_wrists_to_box_median_m": float(np.median(np.linalg.norm(human.mean(1) - human_box, axis=1)[held])),
    }


def render(emb, traj, frames: tuple[int, ...]) -> np.ndarray:
    """(rows = frames) x (columns = the scene's cameras) RGB image of the kinematic replay."""
    from rwsdk_mujoco.render import offscreen_renderer

    sim = rwsdk.get_plugin("simulator", "mujoco")
    state: dict = {}
    rows: dict[int, np.ndarray] = {}

    def on_frame(k: int) -> None:
        if k not in frames:
            return
        sc = sim.last_scene
        if "r" not in state:
            state["r"] = offscreen_renderer(sc.model, HEIGHT, WIDTH)
        panels = []
        for cam in sc.cameras:
            state["r"].update_scene(sc.data, camera=cam)
            panels.append(state["r"].render())
        rows[k] = np.concatenate(panels, axis=1)

    rep = sim.replay(emb, traj, on_frame=on_frame)
    state["r"].close()
    if not rep.success:
        raise SystemExit(f"replay failed: {rep.reason}")
    return np.concatenate([rows[k] for k in frames], axis=0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("take", type=Path, nargs="?", default=TAKE)
    ap.add_argument("out", type=Path, nargs="?", default=REPO / "docs" / "embodiments" / "img" / "g1_omomo_carry.png")
    ap.add_argument("--robot", default="g1")
    args = ap.parse_args()
    import imageio.v2 as imageio

    demo = load_take(args.take)
    emb = rwsdk.get_embodiment(args.robot)
    traj = rwsdk.retarget(demo, emb)
    assert traj.objects, "the humanoid trajectory carries no object"
    print(json.dumps({"robot": args.robot, "frames": traj.num_frames, "objects": [o.name for o in traj.objects],
                      "ms_per_frame": round(traj.metadata["ms_per_frame"], 2), **wrist_distances(emb, traj, demo)}))  # fmt: skip
    args.out.parent.mkdir(parents=True, exist_ok=True)
    imageio.imwrite(args.out, render(emb, traj, FRAMES))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
