"""The clock policy (rwsdk.core.clock.check_clock) in the adapters: clocks read from files (TUM timestamps,
FoundationPose ns stems) are refused when duplicate, backwards or two streams merged, naming the lines / files;
clocks made from frame numbers (BOP im_id / fps, HaMeR frame / fps, COLMAP and FoundationPose i / fps) are
recorded in the provenance, and an ``fps`` option above 1 kHz is refused before anything is read."""

from __future__ import annotations

import numpy as np
import pytest
from adapters_testlib import random_poses, write_bop_scene, write_colmap_text, write_tum
from rwsdk_adapters import (
    BopResultsReader,
    BopSceneReader,
    ColmapReader,
    FoundationPoseReader,
    HamerWilorReader,
    TumTrajectoryReader,
)

from rwsdk.core.clock import MAX_RATE_HZ
from rwsdk.errors import FileFormatError, ValidationError

K = np.array([[572.4, 0.0, 325.3], [0.0, 573.6, 242.0], [0.0, 0.0, 1.0]])


def _clock_line(demo) -> str:
    (line,) = [c for c in demo.provenance["conversions"] if "clock:" in c]
    return line


def test_tum_duplicate_timestamp_names_both_lines(tmp_path):
    p = tmp_path / "traj.txt"
    write_tum(p, [0.0, 0.1, 0.1, 0.2], random_poses(np.random.default_rng(1), 4))
    with pytest.raises(FileFormatError, match=r"line 3 and line 4 are duplicate \(0\.1 then 0\.1 s\), 1 non-increasing"):
        TumTrajectoryReader().read(p)


def test_tum_two_streams_merged_are_refused_as_irregular(tmp_path):
    """Each capture instant written twice 90 us apart (two cameras' poses in one file), as HOT3D's files were."""
    t = np.arange(10) / 30.0
    stamps = np.sort(np.r_[t, t + 90e-6]) + 1305031102.0
    p = tmp_path / "traj.txt"
    write_tum(p, stamps, random_poses(np.random.default_rng(2), len(stamps)))
    with pytest.raises(FileFormatError, match=r"irregular clock, line 2 and line 3 are 0\.0\d+ ms apart, below 25% .* merged"):
        TumTrajectoryReader().read(p)


def test_tum_accepted_clock_is_recorded_with_dropped_frames_kept(tmp_path):
    stamps = np.r_[np.arange(8), 10, 11] / 30.0 + 1305031102.0  # two frames dropped: real time, kept
    p = tmp_path / "traj.txt"
    write_tum(p, stamps, random_poses(np.random.default_rng(3), len(stamps)))
    demo = TumTrajectoryReader().read(p)
    np.testing.assert_allclose(demo.timestamps, stamps - stamps[0], atol=1e-6)
    assert _clock_line(demo).startswith("clock: 10 frames, nominal step 33.33 ms (30 Hz")
    assert "steps 33.33-100 ms" in _clock_line(demo)


def test_foundationpose_ns_stems_in_pairs_name_the_files(tmp_path):
    d = tmp_path / "debug" / "ob_in_cam"
    d.mkdir(parents=True)
    ns = [1_000_000_000 + k * 33_333_333 + j * 50_000 for k in range(4) for j in (0, 1)]
    for stem, P in zip(ns, random_poses(np.random.default_rng(4), len(ns))):
        np.savetxt(d / f"{stem}.txt", P)
    with pytest.raises(FileFormatError, match=rf"{ns[0]}\.txt and {ns[1]}\.txt are 0\.05 ms apart.*nanoseconds"):
        FoundationPoseReader().read(d.parent, stem_unit="ns")
    assert "; clock: 8 frames, nominal step 33.33 ms" in _clock_line(FoundationPoseReader().read(d.parent))  # i / fps


def test_bop_subsampled_image_ids_are_real_time_not_merged_streams(tmp_path):
    """BOP test sets often keep some images only: im_id 0, 1, 2, 40, 80 are whole frames of real time (short and
    long steps); the clock is accepted, with exact steps, and recorded."""
    ids = [0, 1, 2, 40, 80]
    rng = np.random.default_rng(5)
    write_bop_scene(tmp_path / "000001", ids, {1: random_poses(rng, 5, 0.5)}, K, random_poses(rng, 5, 1.0))
    demo = BopSceneReader().read(tmp_path / "000001", fps=30.0)
    np.testing.assert_allclose(demo.timestamps, np.array(ids) / 30.0)
    assert "steps of whole frames" in _clock_line(demo) and "steps 33.33-1333 ms" in _clock_line(demo)


@pytest.mark.parametrize("fps", [MAX_RATE_HZ * 1.5, 0.0, float("nan"), True])
def test_an_fps_option_outside_0_to_1khz_is_refused_by_every_index_clock_adapter(tmp_path, fps):
    rng = np.random.default_rng(6)
    write_bop_scene(tmp_path / "000001", [0, 1], {1: random_poses(rng, 2, 0.5)}, K, random_poses(rng, 2, 1.0))
    write_colmap_text(tmp_path / "colmap", ["a.png", "b.png"], random_poses(rng, 2, 1.0), "PINHOLE 64 48 50 51 32 24")
    fp = tmp_path / "fp" / "ob_in_cam"
    fp.mkdir(parents=True)
    np.savetxt(fp / "0.txt", np.eye(4))
    np.savez(tmp_path / "hamer.npz", frame=np.array([0]), is_right=np.array([1]), pred_keypoints_3d=np.zeros((1, 21, 3)),
             pred_cam_t_full=np.ones((1, 3)), left_flipped_back=np.bool_(True))  # fmt: skip
    (tmp_path / "r.csv").write_text("scene_id,im_id,obj_id,score,R,t,time\n")
    calls = [
        (BopSceneReader(), tmp_path / "000001"),
        (BopResultsReader(), tmp_path / "r.csv"),
        (ColmapReader(), tmp_path / "colmap"),
        (FoundationPoseReader(), fp.parent),
        (HamerWilorReader(), tmp_path / "hamer.npz"),
    ]
    for reader, path in calls:
        with pytest.raises(ValidationError, match=r"option fps.*a frame rate in \(0, 1000\] \[Hz\]"):
            reader.read(path, fps=fps)
    assert "clock: 2 frames, nominal step 1 ms (1000 Hz" in _clock_line(ColmapReader().read(tmp_path / "colmap", fps=MAX_RATE_HZ))
