"""MediaPipeKeypointsReader on the bundled real sample and on variants written here."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rwsdk_readers.mediapipe_npy import MediaPipeKeypointsReader

import rwsdk
from rwsdk.errors import FileFormatError, ValidationError

REPO = Path(__file__).resolve().parents[3]
SAMPLE = REPO / "rwsdk" / "samples" / "mediapipe_right_hand" / "right_hand_keypoints.npy"


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(7)


@pytest.fixture(scope="module")
def sample_array() -> np.ndarray:
    return np.load(SAMPLE)


def save_npy(tmp_path: Path, arr: np.ndarray, name: str = "kp.npy") -> Path:
    p = tmp_path / name
    np.save(p, arr)
    return p


def test_sample(sample_array):
    demo = MediaPipeKeypointsReader().read(SAMPLE)
    hand = demo.hand("right")
    assert demo.num_frames == 621 and hand.num_valid == 621 and demo.frame == "world"
    assert demo.fps == pytest.approx(30.0) and demo.duration == pytest.approx(620 / 30)
    np.testing.assert_array_equal(hand.keypoints, sample_array)
    np.testing.assert_array_equal(hand.wrist_pose, np.broadcast_to(np.eye(4), (621, 4, 4)))
    # MANO-convention wrist frame: middle MCP on +z, about 9-10 cm from the wrist
    mid = hand.keypoints[:, 9]
    assert np.all(mid[:, 2] > 0.07) and np.abs(mid[:, :2]).max() < 1e-9
    prov = demo.provenance
    assert {"dataset", "license", "quaternion_order_read", "frame_read", "conversions", "assumptions"} <= set(prov)
    assert "MIT" in prov["license"]
    assert any("fps=30" in a for a in prov["assumptions"]) and any("side='right'" in a for a in prov["assumptions"])
    assert "wrist frame" in prov["demo_frame"] and "identity" in prov["demo_frame"]


def test_load_demo_finds_the_reader_and_native_round_trip(tmp_path):
    demo = rwsdk.load_demo(SAMPLE)
    assert demo.provenance["reader"] == "mediapipe"
    back = rwsdk.load(rwsdk.save(demo, tmp_path / "d.npz"))
    np.testing.assert_array_equal(back.hand("right").keypoints, demo.hand("right").keypoints)
    assert back.provenance["assumptions"] == demo.provenance["assumptions"]
    assert not MediaPipeKeypointsReader().sniff(tmp_path / "d.npz")  # a native file is not ours


def test_options_fps_and_side(sample_array, tmp_path):
    p = save_npy(tmp_path, sample_array[:50])
    demo = MediaPipeKeypointsReader().read(p, fps=60, side="left")
    assert demo.hands[0].side == "left" and demo.num_frames == 50
    np.testing.assert_allclose(demo.timestamps, np.arange(50) / 60.0)
    assert any("fps=60" in a and "option" not in a for a in demo.provenance["assumptions"])
    with pytest.raises(ValidationError, match="fps"):
        MediaPipeKeypointsReader().read(p, fps=0)
    with pytest.raises(ValidationError, match="side"):
        MediaPipeKeypointsReader().read(p, side="middle")
    with pytest.raises(ValidationError, match="unknown"):
        MediaPipeKeypointsReader().read(p, frame_rate=30)


@pytest.mark.parametrize("T", [1, 2, 17])
def test_any_length_and_dtype(rng, sample_array, tmp_path, T):
    kp = sample_array[rng.choice(len(sample_array), size=T)].astype(np.float32)
    p = save_npy(tmp_path, kp)
    assert MediaPipeKeypointsReader().sniff(p)
    hand = MediaPipeKeypointsReader().read(p).hands[0]
    assert hand.num_frames == T and hand.keypoints.dtype == np.float64
    np.testing.assert_array_equal(hand.keypoints, kp.astype(np.float64))


def test_nan_rows_mark_frames_invalid_and_keep_missing(sample_array, tmp_path):
    kp = sample_array[:10].copy()
    kp[2] = np.nan  # whole frame missing
    kp[5, 7] = np.nan  # one keypoint missing
    hand = MediaPipeKeypointsReader().read(save_npy(tmp_path, kp)).hands[0]
    assert hand.valid.tolist() == [True, True, False, True, True, False, True, True, True, True]
    assert not hand.keypoint_valid[2].any()
    assert hand.keypoint_valid[5].sum() == 20 and not hand.keypoint_valid[5, 7]
    assert np.isnan(hand.keypoints[5, 7]).all() and np.isfinite(hand.keypoints[5, 8]).all()
    assert hand.num_valid == 8


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda a: a.__setitem__((3, 7, 1), np.nan), r"frame 3, keypoint 7 \(index_dip\): NaN in y only"),
        (lambda a: a.__setitem__((4, 2, 0), np.inf), r"frame 4, keypoint 2 \(thumb_mcp\), x: inf"),
    ],
    ids=["partial-nan", "inf"],
)
def test_other_non_finite_patterns_are_explained(sample_array, tmp_path, edit, message):
    kp = sample_array[:10].copy()
    edit(kp)
    with pytest.raises(FileFormatError, match=message):
        MediaPipeKeypointsReader().read(save_npy(tmp_path, kp))


@pytest.mark.parametrize("shape", [(10, 20, 3), (21, 3), (0, 21, 3), (10, 21, 2)])
def test_wrong_shapes(tmp_path, shape):
    p = save_npy(tmp_path, np.zeros(shape))
    assert not MediaPipeKeypointsReader().sniff(p)
    with pytest.raises(FileFormatError, match=r"expected shape \(T, 21, 3\)"):
        MediaPipeKeypointsReader().read(p)


def test_garbage_and_foreign_files(tmp_path):
    r = MediaPipeKeypointsReader()
    (tmp_path / "junk.npy").write_bytes(b"not numpy at all")
    assert not r.sniff(tmp_path / "junk.npy")
    with pytest.raises(FileFormatError, match="cannot read"):
        r.read(tmp_path / "junk.npy")
    (tmp_path / "junk.npz").write_bytes(b"PK\x03\x04broken")
    assert not r.sniff(tmp_path / "junk.npz")
    assert not r.sniff(tmp_path) and not r.sniff(tmp_path / "missing.npy")
    assert not r.sniff(save_npy(tmp_path, np.array(["a"] * 63).reshape(1, 21, 3), "str.npy"))
    assert not r.sniff(REPO / "tests" / "data" / "bvh_cmu" / "131_01.bvh")


def test_npz_with_timestamps_side_valid(sample_array, tmp_path):
    kp = sample_array[:6]
    ts = np.array([0.0, 0.1, 0.25, 0.32, 0.5, 0.9])  # irregular, but no step below 25 % of the nominal 0.18 s
    valid = np.array([True, True, False, True, True, True])
    p = tmp_path / "hand.npz"
    np.savez(p, keypoints=kp, timestamps=ts, side=np.array("left"), valid=valid)
    r = MediaPipeKeypointsReader()
    assert r.sniff(p)
    demo = r.read(p)
    hand = demo.hands[0]
    assert hand.side == "left" and hand.valid.tolist() == valid.tolist()
    np.testing.assert_array_equal(demo.timestamps, ts)
    assert demo.provenance["conversions"][1].startswith("timestamps from the file; clock: 6 frames, nominal step 180 ms")
    with pytest.raises(ValidationError, match="fps"):
        r.read(p, fps=30)
    with pytest.raises(FileFormatError, match="side 'left'"):
        r.read(p, side="right")
    np.savez(p, keypoints=kp, timestamps=ts[::-1])
    with pytest.raises(FileFormatError, match="not strictly increasing at frame 1"):
        r.read(p)
    np.savez(p, keypoints=kp, valid=valid.astype(int))
    with pytest.raises(FileFormatError, match="valid: expected a \\(6,\\) bool"):
        r.read(p)
    np.savez(p, points=kp)
    assert not r.sniff(p)
    with pytest.raises(FileFormatError, match="no 'keypoints' array"):
        r.read(p)


def test_millimetres_are_flagged(sample_array, tmp_path):
    with pytest.warns(UserWarning, match="not a hand's in metres"):
        MediaPipeKeypointsReader().read(save_npy(tmp_path, sample_array[:5] * 1000.0))


def test_not_wrist_relative_is_said(sample_array, tmp_path):
    kp = sample_array[:5] + np.array([0.3, -0.1, 0.6])
    with pytest.warns(UserWarning, match="not wrist-relative"):
        demo = MediaPipeKeypointsReader().read(save_npy(tmp_path, kp))
    assert demo.hands[0].wrist_pose is None
    assert "not wrist-relative" in demo.provenance["frame_read"]


@pytest.mark.parametrize("suffix", [".npy", ".npz", ".NPY", ""])
def test_sniff_never_raises_on_random_bytes(tmp_path, suffix):
    rng = np.random.default_rng(12)
    for k in range(5):
        p = tmp_path / f"f{k}{suffix}"
        head = b"\x93NUMPY" if k % 2 else b"PK\x03\x04"
        p.write_bytes(head + rng.integers(0, 256, size=int(rng.integers(0, 200)), dtype=np.uint8).tobytes())
        assert MediaPipeKeypointsReader().sniff(p) is False
