"""``metadata["ms_per_frame"]`` means the same for every embodiment kind (docs/cli.md): the wall time of the
embodiment's whole retarget call per output frame, set by :func:`rwsdk.retarget`; a kind's solver loop alone is
``solver_ms_per_frame``."""

from __future__ import annotations

import time

import pytest

import rwsdk


@pytest.mark.parametrize("name", ["panda", "allegro-right"])
def test_ms_per_frame_is_the_whole_retarget_call(name: str) -> None:
    pytest.importorskip("pinocchio")
    demo = rwsdk.load_sample("pick_and_place")
    emb = rwsdk.get_embodiment(name)
    rwsdk.retarget(demo, emb)  # model loading and compiled kernels out of the way
    start = time.perf_counter()
    traj = rwsdk.retarget(demo, emb)
    outer_ms = 1e3 * (time.perf_counter() - start) / traj.num_frames
    ms = traj.metadata["ms_per_frame"]
    assert 0.0 < ms <= outer_ms
    if "solver_ms_per_frame" in traj.metadata:  # the arm's IK loop is a part of the call
        assert 0.0 < traj.metadata["solver_ms_per_frame"] < ms
