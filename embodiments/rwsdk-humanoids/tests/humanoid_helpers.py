"""Shared helpers of the rwsdk-humanoids tests: the CMU BVH demo and cached embodiments / results."""

from __future__ import annotations

import functools
from pathlib import Path

import pytest

import rwsdk

REPO = Path(__file__).resolve().parents[3]
CMU_BVH = REPO / "tests" / "data" / "bvh_cmu" / "131_01.bvh"
HUMANOIDS = ("g1", "talos", "h1")


@functools.cache
def cmu_demo() -> rwsdk.HOIDemo:
    """The CMU 131_01 walk in the canonical frame (built from hips and shoulders)."""
    if not CMU_BVH.is_file():
        pytest.skip(f"the CMU BVH sample is missing: {CMU_BVH}")
    demo = rwsdk.load_demo(CMU_BVH, reader="bvh")
    return rwsdk.canonicalize(demo)[0]


@functools.cache
def embodiment(rid: str):
    """The embodiment plugin ``rid`` (skips when its model wheel is not installed)."""
    from rwsdk.errors import MissingDependencyError

    emb = rwsdk.get_embodiment(rid)
    try:
        emb.model  # noqa: B018 - loads the model
    except MissingDependencyError as exc:
        pytest.skip(str(exc))
    return emb


@functools.cache
def cmu_trajectory(rid: str) -> rwsdk.RobotTrajectory:
    """``rid`` retargeted from the CMU walk (computed once per session)."""
    return embodiment(rid).retarget(cmu_demo())


def edited_robot_dir(tmp_path, rid: str, old: str, new: str):
    """A copy of robot directory ``rid`` under ``tmp_path`` whose spec.toml has ``old`` replaced by ``new`` once."""
    import shutil

    from rwsdk_humanoids import robots_dir

    d = tmp_path / rid
    shutil.copytree(robots_dir() / rid, d)
    text = (d / "spec.toml").read_text()
    assert old in text
    (d / "spec.toml").write_text(text.replace(old, new, 1))
    return d
