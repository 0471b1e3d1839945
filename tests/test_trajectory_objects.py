"""RobotTrajectory.objects: the demo's objects carried on the trajectory's clock."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import rwsdk
from rwsdk import errors
from rwsdk.conventions import make_pose


def _box(t: np.ndarray, name: str = "box") -> rwsdk.ObjectTrack:
    p = np.stack([0.3 + 0.1 * t, np.zeros_like(t), 0.8 + 0 * t], axis=1)
    return rwsdk.ObjectTrack(name, t, make_pose(np.eye(3), p), scale=0.5)


def _traj(t: np.ndarray, objects=()) -> rwsdk.RobotTrajectory:
    return rwsdk.RobotTrajectory("arm", ("j1", "j2"), t, np.zeros((len(t), 2)), objects=objects)


def test_objects_default_empty_and_kept_as_tuple():
    t = np.arange(5) / 30.0
    assert _traj(t).objects == ()
    tr = _traj(t, [_box(t), _box(t, "lid")])
    assert isinstance(tr.objects, tuple) and [o.name for o in tr.objects] == ["box", "lid"]
    moved = dataclasses.replace(tr, q=np.ones((5, 2)))
    assert moved.objects == tr.objects


def test_objects_must_share_the_clock_and_have_unique_names():
    t = np.arange(5) / 30.0
    with pytest.raises(errors.ValidationError, match=r"objects\[0\]\(box\).timestamps.*5 frames"):
        _traj(t, (_box(t[:4]),))
    with pytest.raises(errors.ValidationError, match=r"objects\[0\]\(box\).timestamps.*off by"):
        _traj(t, (_box(t + 0.01),))
    with pytest.raises(errors.ValidationError, match="unique object names"):
        _traj(t, (_box(t), _box(t)))
    with pytest.raises(errors.ValidationError, match=r"objects\[1\].*ObjectTrack"):
        _traj(t, (_box(t), "box"))
    with pytest.raises(errors.ValidationError, match="tuple of ObjectTrack"):
        _traj(t, _box(t))
