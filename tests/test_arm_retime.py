"""Retiming of arm retargeting where the joint velocity limits bind (rwsdk.embodiments.arm.retime), on real
arms with the real IK: Kinova Gen3 lags behind a fast generated demo (seed 103 at speed 2) under its velocity
limits although every target is in reach; slowed down there, it tracks every frame."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rwsdk.canonical import canonicalize
from rwsdk.core.grasp import GraspAction
from rwsdk.embodiments.arm.retime import (
    RetimeOptions,
    output_period,
    resample_grasp,
    scale_cap,
    scale_factors,
    speed_ratios,
    stretched_timeline,
)
from rwsdk.errors import TimestampError, ValidationError
from rwsdk.plugins.registry import get_plugin
from rwsdk.retargeting import get_embodiment
from rwsdk.synthetic import generate_pick_and_place


def _grasp(seed: int, speed: float) -> GraspAction:
    demo = canonicalize(generate_pick_and_place(seed=seed, speed=speed))[0]
    return get_plugin("estimator", "robowheel_grasp").estimate(demo, side="right")


@pytest.fixture(scope="module")
def kinova():
    return get_embodiment("kinova_gen3")


@pytest.fixture(scope="module")
def fast_grasp() -> GraspAction:
    return _grasp(103, 2.0)


@pytest.fixture(scope="module")
def fast_solves(kinova, fast_grasp):
    return kinova.retarget_actions(fast_grasp), kinova.retarget_actions(fast_grasp, retime=True)


def test_fast_demo_lags_under_velocity_limits_and_converges_after_retiming(kinova, fast_grasp, fast_solves) -> None:
    plain, timed = fast_solves
    free = kinova.retarget_actions(fast_grasp, options=kinova.ik_options(None))
    assert free.converged.all()  # every target is in reach when speed is free ...
    assert plain.converged.mean() < 0.8  # ... but the arm lags under its velocity limits
    info = timed.metadata["retime"]
    assert info["retimed"] and info["reached_after"] == 1.0
    assert timed.converged.all()
    assert 1.05 < info["stretch"] <= info["max_scale"] <= info["scale_cap"]
    assert timed.num_frames > fast_grasp.num_frames


def test_retimed_timeline_is_monotone_uniform_and_within_velocity_limits(kinova, fast_grasp, fast_solves) -> None:
    _, timed = fast_solves
    t, t0 = timed.timestamps, fast_grasp.timestamps
    dt = np.diff(t)
    assert (dt > 0).all() and np.allclose(dt, dt[0])
    assert dt[0] <= np.median(np.diff(t0)) + 1e-12  # never a longer period than the IK's dt
    assert t[0] == pytest.approx(t0[0])
    assert t[-1] - t[0] == pytest.approx(timed.metadata["retime"]["stretch"] * (t0[-1] - t0[0]))
    scale = np.asarray(timed.metadata["time_scale"])
    assert scale.shape == (timed.num_frames,) and (scale >= 1.0).all() and scale.max() > 1.0
    speed = np.abs(np.diff(timed.q[:, : kinova.spec.dof], axis=0)) / dt[:, None]
    assert (speed <= np.asarray(kinova.model.velocity_limit) * (1 + 1e-9)).all()


def test_source_time_maps_every_frame_back_to_the_demo(fast_grasp, fast_solves) -> None:
    _, timed = fast_solves
    src = np.asarray(timed.metadata["source_time"])
    t, poses = fast_grasp.timestamps, fast_grasp.ee_poses
    assert src.shape == (timed.num_frames,) and (np.diff(src) >= 0).all()
    assert src[0] == pytest.approx(t[0]) and src[-1] == pytest.approx(t[-1])
    for i in range(3):  # targets play the demo's gripper positions at the source times
        np.testing.assert_allclose(timed.targets[:, i, 3], np.interp(src, t, poses[:, i, 3]), atol=1e-9)
    lo = np.clip(np.searchsorted(t, src, side="right") - 1, 0, len(t) - 2)
    a = (src - t[lo]) / (t[lo + 1] - t[lo])
    R0, R1, Rk = (Rotation.from_matrix(x) for x in (poses[lo, :3, :3], poses[lo + 1, :3, :3], timed.targets[:, :3, :3]))
    np.testing.assert_allclose((R0.inv() * Rk).magnitude(), a * (R0.inv() * R1).magnitude(), atol=1e-7)
    on = np.isclose(a, 0.0, atol=1e-9) | np.isclose(a, 1.0, atol=1e-9)  # samples on a source frame: its pose
    assert on[0] and on[-1]
    np.testing.assert_allclose(timed.targets[on], poses[(lo + np.round(a).astype(int))[on]], atol=1e-9)


def test_demo_that_needs_no_retiming_is_returned_unchanged(kinova) -> None:
    grasp = _grasp(0, 1.0)
    plain, timed = kinova.retarget_actions(grasp), kinova.retarget_actions(grasp, retime=True)
    assert plain.converged.all()
    assert timed.metadata["retime"]["retimed"] is False and "source_time" not in timed.metadata
    np.testing.assert_array_equal(timed.timestamps, grasp.timestamps)
    np.testing.assert_array_equal(timed.q, plain.q)


def test_without_velocity_limits_nothing_is_retimed(kinova, fast_grasp) -> None:
    traj = kinova.retarget_actions(fast_grasp, options=kinova.ik_options(None), retime=True)
    assert traj.metadata["retime"]["retimed"] is False and "dt is None" in traj.metadata["retime"]["reason"]
    np.testing.assert_array_equal(traj.timestamps, fast_grasp.timestamps)


def test_resample_on_the_source_clock_is_the_identity_and_keeps_gaps(fast_grasp) -> None:
    g = fast_grasp
    same = resample_grasp(g, g.timestamps, g.timestamps)
    np.testing.assert_allclose(same.ee_poses[g.valid], g.ee_poses[g.valid], atol=1e-12)
    np.testing.assert_allclose(same.closure, g.closure, atol=1e-12)
    assert [(s.label, s.start, s.end) for s in same.segments] == [(s.label, s.start, s.end) for s in g.segments]
    valid = g.valid.copy()
    valid[20] = False
    holed = GraspAction(g.side, g.timestamps, np.where(valid[:, None, None], g.ee_poses, np.nan), g.closure, valid=valid)
    mid = 0.5 * (g.timestamps[:-1] + g.timestamps[1:])
    half = resample_grasp(holed, mid + 1.0, mid)
    assert not half.valid[19] and not half.valid[20] and half.valid[18] and half.valid[21]
    assert np.isnan(half.ee_poses[19]).all()


def test_scale_factors_never_compress_and_cover_the_raw_demand() -> None:
    ratio = np.zeros(60)
    ratio[30] = 2.0
    opts = RetimeOptions(headroom=0.8, smooth_frames=5)
    f = scale_factors(ratio, opts)
    assert (f >= 1.0).all() and f[30] >= 2.0 / 0.8 and f[:20].max() == 1.0 and f[40:].max() == 1.0
    np.testing.assert_array_equal(scale_factors(np.full(10, 0.5), opts), np.ones(10))
    assert scale_factors(np.full(5, 100.0), opts).max() == opts.start_scale  # the first solve starts at start_scale
    assert scale_factors(np.full(5, 100.0), opts, cap=50.0).max() == 50.0


def test_scale_cap_is_the_largest_demand_unless_fixed() -> None:
    """No fixed cap by default: the factors may grow up to what the fastest interval asks for (ratio / headroom),
    never further; a given max_scale is the cap; a demand below 1 caps at 1 (nothing to slow down)."""
    ratio = np.array([0.2, 3.0, 8.5, 1.0])
    assert scale_cap(ratio, RetimeOptions(headroom=0.85)) == pytest.approx(10.0)
    assert scale_cap(ratio, RetimeOptions(max_scale=4.0)) == 4.0
    assert scale_cap(np.full(3, 0.5), RetimeOptions()) == 1.0
    assert scale_factors(ratio, RetimeOptions(start_scale=20.0)).max() == pytest.approx(10.0)  # start above the cap


def test_stretched_timeline_keeps_unstretched_frames_on_the_source_clock() -> None:
    t = np.arange(11) * 0.1
    scale = np.ones(10)
    scale[4:6] = 1.7  # 0.14 s extra, rounded up to 2 periods
    new_t, src, period = stretched_timeline(t, scale, 0.1)
    assert period == pytest.approx(0.1) and len(new_t) == 13
    np.testing.assert_allclose(src[:5], t[:5], atol=1e-12)
    np.testing.assert_allclose(src[-5:], t[-5:], atol=1e-12)
    assert (np.diff(src) > 0).all()


@pytest.mark.parametrize(
    ("t", "scale", "error"),
    [
        pytest.param([0.0, np.nan, 0.2], [1.0, 1.0], ValidationError, id="nan-timestamp"),
        pytest.param([0.0, 0.2, 0.1], [1.0, 1.0], TimestampError, id="non-monotone-timestamps"),
        pytest.param([0.0, 0.1, 0.2], [1.0, 0.5], ValidationError, id="compressing-scale"),
        pytest.param([0.0, 0.1, 0.2], [1.0, np.nan], ValidationError, id="nan-scale"),
        pytest.param([0.0, 0.1, 0.2], [1.0], ValidationError, id="scale-length"),
    ],
)
def test_bad_timeline_input_is_a_typed_error(t, scale, error) -> None:
    with pytest.raises(error):
        stretched_timeline(np.asarray(t), np.asarray(scale), 0.1)


def test_bad_resample_and_option_input_is_a_typed_error(kinova, fast_grasp) -> None:
    t = fast_grasp.timestamps
    with pytest.raises(ValidationError, match="source_t"):
        resample_grasp(fast_grasp, t, t + 1.0)  # outside the grasp's clock
    with pytest.raises(ValidationError, match="source_t"):
        resample_grasp(fast_grasp, t, t[::-1].copy())  # runs backwards
    with pytest.raises(TimestampError):
        resample_grasp(fast_grasp, t[::-1].copy(), t)
    with pytest.raises(ValidationError, match="velocity_limit"):
        speed_ratios(np.zeros((3, 2)), np.arange(3.0), np.array([1.0, np.nan]), np.ones(3, bool))
    with pytest.raises(ValidationError, match="headroom"):
        RetimeOptions(headroom=0.0)
    for bad in (0.5, np.inf, True, "8"):
        with pytest.raises(ValidationError, match="max_scale"):
            RetimeOptions(max_scale=bad)
        with pytest.raises(ValidationError, match="start_scale"):
            RetimeOptions(start_scale=bad)
    with pytest.raises(ValidationError, match="retime"):
        kinova.retarget_actions(fast_grasp, retime="yes")


def test_a_given_anchor_is_solved_at_its_source_time_after_retiming(kinova, fast_grasp, fast_solves) -> None:
    plain, _ = fast_solves
    anchor = int(plain.metadata["anchor_frame"]) + 5
    timed = kinova.retarget_actions(fast_grasp, anchor=anchor, retime=True)
    assert timed.metadata["retime"]["retimed"] and timed.converged.all()
    new_anchor = timed.metadata["anchor_frame"]
    src = np.asarray(timed.metadata["source_time"])
    nearest = np.min(np.abs(src - fast_grasp.timestamps[anchor]))
    assert abs(src[new_anchor] - fast_grasp.timestamps[anchor]) == pytest.approx(nearest)
    assert nearest <= np.median(np.diff(fast_grasp.timestamps))


def test_output_period_is_never_shorter_than_the_source_mean_period_nor_one_over_max_fps() -> None:
    regular = np.arange(31) / 30.0
    assert output_period(regular, 1 / 30.0, 240.0) == pytest.approx(1 / 30.0)
    paired = np.sort(np.r_[regular[::2], regular[::2] + 90e-6])  # two streams merged: median step 90 us
    assert output_period(paired, float(np.median(np.diff(paired))), 240.0) == pytest.approx(paired[-1] / (len(paired) - 1))
    assert output_period(np.arange(11) * 1e-3, 1e-3, 240.0) == pytest.approx(1 / 240.0)  # a 1 kHz source: 240 fps
    t = np.arange(11) * 0.1
    scale = np.full(10, 1.55)  # 1.55 s stretched: 155 periods of 0.01 s, or at most 150 fps
    new_t, _, period = stretched_timeline(t, scale, 1 / 150.3, 1 / 150.0)
    assert period >= 1 / 150.0 and 1 / np.diff(new_t).max() <= 150.0 * (1 + 1e-12)
    new_t, _, period = stretched_timeline(t, scale, 1 / 150.3)  # without the floor: one frame more, > 150 fps
    assert 1 / period > 150.0
    with pytest.raises(ValidationError, match="max_fps"):
        RetimeOptions(max_fps=0.0)


def test_retiming_a_paired_clock_samples_at_the_source_rate_not_at_the_short_step(kinova, fast_grasp) -> None:
    """Two merged streams (steps 90 us, then the rest of two periods) once made 10 000 fps trajectories."""
    t0 = fast_grasp.timestamps
    t = t0.copy()
    t[1::2] = t0[0:-1:2] + 90e-6
    paired = dataclasses.replace(fast_grasp, timestamps=t, segments=())
    traj = kinova.retarget_actions(paired, retime=True)
    info = traj.metadata["retime"]
    assert info["retimed"] and info["source_fps"] == pytest.approx((len(t) - 1) / (t[-1] - t[0]))
    fps = (traj.num_frames - 1) / (traj.timestamps[-1] - traj.timestamps[0])
    assert fps == pytest.approx(info["fps"]) and fps <= info["source_fps"] * (1 + 1e-9) + 1.0 / (t[-1] - t[0])
    assert traj.num_frames <= info["stretch"] * (len(t) - 1) + 2  # the stretch, not the short step, sets the count
    capped = kinova.retarget_actions(fast_grasp, retime=RetimeOptions(max_fps=10.0))
    assert capped.metadata["retime"]["retimed"] and capped.metadata["retime"]["fps"] <= 10.0
    assert 1.0 / np.diff(capped.timestamps).min() <= 10.0 * (1 + 1e-9)
