"""Real episodes of two embodiments for the read-back tests: the two rendered panda episodes of
``rwsdk_export_testdata`` (pick-and-place seeds 0 and 1, 64 x 48 ``third_person`` frames) and a ur5e episode
(seed 2, replayed in MuJoCo, no frames): 10-D and 8-D actions, a gripper that opens and closes, one object."""

from __future__ import annotations

import functools


@functools.lru_cache(maxsize=1)
def mixed_episodes() -> tuple:
    from rwsdk_export import Episode
    from rwsdk_export_testdata import rendered_episodes

    import rwsdk

    demo = rwsdk.canonicalize(rwsdk.generate_pick_and_place(seed=2))[0]
    emb = rwsdk.get_embodiment("ur5e")
    traj = rwsdk.retarget(demo, emb)
    rep = rwsdk.get_plugin("simulator", "mujoco").replay(emb, traj, demo)
    return (*rendered_episodes(), Episode("seed2__ur5e", demo, traj, rep.to_dict()))
