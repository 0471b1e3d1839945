"""Three replayed panda episodes with their simulated state and two cameras, for the LeRobot tests.

Pick-and-place demos (seeds 0, 1) and the hand-mirrored seed 0 (a left hand, so both hand sides appear),
retargeted to panda, replayed in MuJoCo with a 64 x 48 ``third_person`` and ``wrist`` camera, the replay's joint
state and camera poses recorded by :class:`rwsdk_export.replay_state.ReplayRecorder`. Three episodes in one video
file are what it takes for h264 B-frames to break LeRobot's timestamp tolerance after the second join.
"""

from __future__ import annotations

import functools
import os

import pytest

CAMERAS = ("third_person", "wrist")
WIDTH, HEIGHT = 64, 48


@functools.lru_cache(maxsize=1)
def replayed_episodes() -> tuple:
    from rwsdk_export import Episode
    from rwsdk_export.render import replay_with_frames
    from rwsdk_export.replay_state import ReplayRecorder

    import rwsdk

    if os.environ.get("MUJOCO_GL") not in ("egl", "osmesa"):
        pytest.skip(
            f"offscreen rendering needs MUJOCO_GL=egl/osmesa before mujoco is imported, not {os.environ.get('MUJOCO_GL')!r}"
        )
    sim = rwsdk.get_plugin("simulator", "mujoco")
    emb = rwsdk.get_embodiment("panda")
    mirror = rwsdk.get_plugin("augmenter", "hand_mirror")
    demos = [(f"seed{s}", rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=s))[0]) for s in (0, 1)]
    demos.append(("seed0_mirror", mirror.augment(demos[0][1])[0]))  # canonical in, canonical out
    eps = []
    for name, demo in demos:
        hand = demo.hands[0].side
        traj = rwsdk.retarget(demo, emb, hand=hand)
        rec = ReplayRecorder(sim, len(traj.joint_names), CAMERAS, WIDTH, HEIGHT)
        rep, frames = replay_with_frames(sim, emb, traj, demo, cameras=CAMERAS, width=WIDTH, height=HEIGHT, after_frame=rec)
        eps.append(Episode(f"{name}__panda", demo, traj, rep.to_dict(), frames, replay_state=rec.arrays()))
    return tuple(eps)
