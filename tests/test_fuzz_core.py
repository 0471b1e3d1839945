"""Fuzzing the core constructors: NaN / inf on valid frames, wrong shapes and dtypes, non-unit quaternions,
reversed timestamps and huge mismatched lengths always raise the typed rwsdk.errors error that names the field."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rwsdk import GraspAction, HandTrack, ObjectTrack, RobotTrajectory
from rwsdk.conventions import quat_wxyz_to_matrix
from rwsdk.core.validation import check_unit_quaternions
from rwsdk.errors import LengthMismatchError, NonFiniteError, QuaternionError, RotationError, TimestampError, ValidationError

SETTINGS = settings(max_examples=100, deadline=None, derandomize=True)
T = 6


def _poses(n: int) -> np.ndarray:
    P = np.tile(np.eye(4), (n, 1, 1))
    P[:, :3, 3] = np.linspace(0, 0.1, n)[:, None]
    return P


def _valid_kwargs(kind: str) -> dict:
    t = np.arange(T) / 30.0
    return {
        "hand": {"side": "right", "timestamps": t, "keypoints": np.random.default_rng(0).uniform(-0.1, 0.1, (T, 21, 3))},
        "object": {"name": "box", "timestamps": t, "poses": _poses(T)},
        "grasp": {"side": "right", "timestamps": t, "ee_poses": _poses(T), "closure": np.linspace(0, 1, T)},
        "traj": {"embodiment": "x", "joint_names": ("a", "b"), "timestamps": t, "q": np.zeros((T, 2))},
    }[kind]


CTOR = {"hand": HandTrack, "object": ObjectTrack, "grasp": GraspAction, "traj": RobotTrajectory}
FIELD = {"hand": "keypoints", "object": "poses", "grasp": "ee_poses", "traj": "q"}


@pytest.mark.parametrize("kind", sorted(CTOR))
def test_valid_inputs_construct(kind):
    assert CTOR[kind](**_valid_kwargs(kind)).timestamps.shape == (T,)


@pytest.mark.parametrize("kind", sorted(CTOR))
@SETTINGS
@given(frame=st.integers(0, T - 1), value=st.sampled_from([np.nan, np.inf, -np.inf]), data=st.data())
def test_non_finite_on_a_valid_frame(kind, frame, value, data):
    kw = _valid_kwargs(kind)
    a = kw[FIELD[kind]].copy()
    idx = tuple(data.draw(st.integers(0, s - 1)) for s in a.shape[1:])
    if kind in ("object", "grasp"):
        idx = (data.draw(st.integers(0, 2)), 3)  # the translation column: a rotation entry is also a RotationError
    a[(frame, *idx)] = value
    kw[FIELD[kind]] = a
    with pytest.raises((NonFiniteError, RotationError)) as err:
        CTOR[kind](**kw)
    assert FIELD[kind] in str(err.value)


@pytest.mark.parametrize("kind", sorted(CTOR))
@SETTINGS
@given(shape=st.lists(st.integers(0, 7), min_size=0, max_size=4))
def test_wrong_shapes(kind, shape):
    kw = _valid_kwargs(kind)
    good = kw[FIELD[kind]].shape
    if tuple(shape) == good or (kind == "traj" and len(shape) == 2 and shape[0] == T and shape[1] == 2):
        return
    kw[FIELD[kind]] = np.zeros(shape)
    with pytest.raises(ValidationError):
        CTOR[kind](**kw)


DTYPE_CASES = [
    pytest.param(
        k,
        d,
        marks=[],
    )
    for k in sorted(CTOR)
    for d in ["U5", "complex128", "object", "datetime64[s]"]
]


@pytest.mark.parametrize(("kind", "dtype"), DTYPE_CASES)
def test_wrong_dtypes(kind, dtype):
    kw = _valid_kwargs(kind)
    a = kw[FIELD[kind]]
    kw[FIELD[kind]] = np.zeros(a.shape, dtype=dtype) if dtype != "object" else np.full(a.shape, None, dtype=object)
    with pytest.raises(ValidationError):
        CTOR[kind](**kw)


@pytest.mark.parametrize("kind", sorted(CTOR))
@SETTINGS
@given(perm=st.permutations(list(range(T))))
def test_reversed_or_shuffled_timestamps(kind, perm):
    kw = _valid_kwargs(kind)
    if perm == sorted(perm):
        return
    kw["timestamps"] = kw["timestamps"][list(perm)]
    with pytest.raises(TimestampError):
        CTOR[kind](**kw)


@pytest.mark.parametrize("kind", sorted(CTOR))
@pytest.mark.parametrize("n", [10**5, 10**6])
def test_huge_mismatched_lengths_fail_fast(kind, n):
    """A (n, ...) array (a zero-copy broadcast view) against T timestamps: LengthMismatchError, no allocation."""
    kw = _valid_kwargs(kind)
    a = kw[FIELD[kind]]
    kw[FIELD[kind]] = np.broadcast_to(a[:1], (n, *a.shape[1:]))
    with pytest.raises((LengthMismatchError, ValidationError)):
        CTOR[kind](**kw)


@SETTINGS
@given(q=st.lists(st.floats(-10, 10, allow_nan=False), min_size=4, max_size=4))
def test_non_unit_quaternions(q):
    q = np.array(q)
    norm = np.linalg.norm(q)
    if abs(norm - 1) < 1e-3:
        np.testing.assert_allclose(np.linalg.det(quat_wxyz_to_matrix(q / norm)), 1.0, atol=1e-9)
        return
    with pytest.raises(QuaternionError):
        check_unit_quaternions("q", q[None])


@SETTINGS
@given(q=st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=6))
def test_non_finite_quaternions(q):
    q = np.array(q + [1.0] * (4 - len(q)) if len(q) < 4 else q[:4], dtype=float)
    if np.isfinite(q).all() and abs(np.linalg.norm(q) - 1) < 1e-3:
        return
    with pytest.raises((QuaternionError, NonFiniteError)):
        check_unit_quaternions("q", q[None])
