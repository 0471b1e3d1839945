"""Hostile inputs (issue 22, reliability): each case of the issue is a one-line typed error with a non-zero exit,
refused before allocation (huge headers), before blocking (FIFOs, devices) and before recursing (deep nesting)."""

from __future__ import annotations

import io
import json
import os
import shutil
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from rwsdk.cli.main import main as rwsdk_main
from rwsdk.errors import FileFormatError
from rwsdk.io.input_files import MAX_JSON_DEPTH, check_array_file, loads_json, regular_file

DATA = Path(__file__).resolve().parent / "data"


def huge_npy(shape: tuple[int, ...] = (10**12, 21, 3)) -> bytes:
    """A 5 KB .npy whose header claims ``shape`` float64 (458 TiB for the default)."""
    b = io.BytesIO()
    np.lib.format.write_array_header_1_0(b, {"descr": "<f8", "fortran_order": False, "shape": shape})
    return b.getvalue() + b"\0" * 5000


def one_line_error(capsys, args: list[str], match: str) -> str:
    code = rwsdk_main(args)
    err = capsys.readouterr().err.strip().splitlines()
    assert code not in (0, 3), (code, err)  # 3: an internal (untyped) error
    assert len(err) == 1 and match in err[0], err
    return err[0]


def test_huge_npy_header_is_refused_before_allocation(tmp_path: Path, capsys) -> None:
    (tmp_path / "huge.npy").write_bytes(huge_npy())
    one_line_error(capsys, ["inspect", str(tmp_path / "huge.npy"), "--reader", "mediapipe"], "over this reader's limit")
    with zipfile.ZipFile(tmp_path / "huge.npz", "w") as z:
        z.writestr("keypoints.npy", huge_npy())
    one_line_error(capsys, ["inspect", str(tmp_path / "huge.npz"), "--reader", "mediapipe"], "member 'keypoints.npy'")
    (tmp_path / "short.npy").write_bytes(huge_npy((1000, 21, 3)))  # within the limit, more than the file holds
    with pytest.raises(FileFormatError, match="truncated"):
        check_array_file(tmp_path / "short.npy")


def test_native_file_with_a_huge_member_or_deep_header(tmp_path: Path, capsys) -> None:
    with zipfile.ZipFile(tmp_path / "huge.npz", "w") as z:
        z.writestr("__rwsdk__.npy", huge_npy())
    one_line_error(capsys, ["inspect", str(tmp_path / "huge.npz"), "--reader", "native"], "over this reader's limit")
    deep = ("[" * 100_000 + "]" * 100_000).encode()
    with zipfile.ZipFile(tmp_path / "deep.npz", "w") as z:
        b = io.BytesIO()
        np.save(b, np.frombuffer(deep, dtype=np.uint8))
        z.writestr("__rwsdk__.npy", b.getvalue())
    one_line_error(capsys, ["inspect", str(tmp_path / "deep.npz"), "--reader", "native"], "nests deeper")


def test_corrupt_mediapipe_npz_and_absurd_timestamps(tmp_path: Path, capsys) -> None:
    kp = np.random.default_rng(0).normal(size=(50, 21, 3)) * 0.05
    np.savez_compressed(tmp_path / "mp.npz", keypoints=kp, timestamps=np.arange(50) / 30)
    b = bytearray((tmp_path / "mp.npz").read_bytes())
    b[len(b) // 3 : len(b) // 3 + 200] = b"\x55" * 200
    (tmp_path / "corrupt.npz").write_bytes(bytes(b))
    one_line_error(capsys, ["inspect", str(tmp_path / "corrupt.npz"), "--reader", "mediapipe"], "BadZipFile")
    np.savez(tmp_path / "ts.npz", keypoints=kp[:5], timestamps=np.arange(5) * 1e300)
    one_line_error(capsys, ["inspect", str(tmp_path / "ts.npz"), "--reader", "mediapipe"], "beyond the limit")


def _hot3d(tmp_path: Path) -> Path:
    rec = tmp_path / "P0003_c701bd11"
    shutil.copytree(DATA / "hot3d" / "P0003_c701bd11", rec)
    return rec


def test_hot3d_deep_profile_device_profile_and_huge_timestamp(tmp_path: Path, capsys) -> None:
    pytest.importorskip("rwsdk_readers")
    rec = _hot3d(tmp_path / "a")
    (rec / "umetrack_hand_user_profile.json").write_text("[" * 100_000 + "]" * 100_000)
    one_line_error(capsys, ["inspect", str(rec), "--reader", "hot3d"], "nests deeper")
    rec = _hot3d(tmp_path / "b")
    (rec / "umetrack_hand_user_profile.json").unlink()
    (rec / "umetrack_hand_user_profile.json").symlink_to("/dev/zero")
    one_line_error(capsys, ["inspect", str(rec), "--reader", "hot3d"], "not a regular file")
    rec = _hot3d(tmp_path / "c")
    jsonl = rec / "umetrack_hand_pose_trajectory.jsonl"
    lines = jsonl.read_text().splitlines()
    first = json.loads(lines[0])
    first["timestamp_ns"] = 10**30
    jsonl.write_text("\n".join([json.dumps(first), *lines[1:]]) + "\n")
    one_line_error(capsys, ["inspect", str(rec), "--reader", "hot3d"], "int64 nanoseconds")


def test_bvh_1200_levels_deep(tmp_path: Path, capsys) -> None:
    bvh = ["HIERARCHY", "ROOT r", "{", "OFFSET 0 0 0", "CHANNELS 3 Xposition Yposition Zposition"]
    for i in range(1200):
        bvh += [f"JOINT j{i}", "{", "OFFSET 0 0 1", "CHANNELS 0"]
    bvh += ["End Site", "{", "OFFSET 0 0 1", "}", *["}"] * 1201, "MOTION", "Frames: 1", "Frame Time: 0.033", "0 0 0"]
    (tmp_path / "deep.bvh").write_text("\n".join(bvh) + "\n")
    one_line_error(capsys, ["inspect", str(tmp_path / "deep.bvh"), "--reader", "bvh"], "nests deeper than 256")


@pytest.mark.parametrize("reader", ["mediapipe", "bvh", None])
def test_fifo_inputs_never_hang(tmp_path: Path, reader: str | None) -> None:
    fifo = tmp_path / "in.npy"
    os.mkfifo(fifo)
    args = [sys.executable, "-m", "rwsdk", "inspect", str(fifo), *(["--reader", reader] if reader else [])]
    p = subprocess.run(args, capture_output=True, text=True, timeout=120)  # a hang is a TimeoutExpired failure
    assert p.returncode not in (0, 3) and "not a regular file" in p.stderr and len(p.stderr.strip().splitlines()) == 1


def test_regular_file_and_json_limits(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match="not a regular file"):
        regular_file("/dev/zero")
    with pytest.raises(FileFormatError, match="no such file"):
        regular_file(tmp_path / "missing")
    assert loads_json("[" * MAX_JSON_DEPTH + "]" * MAX_JSON_DEPTH, tmp_path) is not None
    assert loads_json(json.dumps({"a": "[" * 300}), tmp_path) == {"a": "[" * 300}  # brackets inside strings do not count
    with pytest.raises(FileFormatError, match="line 1: invalid JSON"):
        loads_json("{", tmp_path)


def test_native_and_generated_files_respect_the_umask(tmp_path: Path) -> None:
    from rwsdk.io.atomic import atomic_write

    old = os.umask(0o022)
    try:
        with atomic_write(tmp_path / "a.bin") as fh:
            fh.write(b"x")
        assert stat.S_IMODE((tmp_path / "a.bin").stat().st_mode) == 0o644
        os.umask(0o077)
        with atomic_write(tmp_path / "b.bin") as fh:
            fh.write(b"x")
        assert stat.S_IMODE((tmp_path / "b.bin").stat().st_mode) == 0o600
    finally:
        os.umask(old)


# --- commands that did nothing useful exit non-zero with one line ---------------------------------


def _panda_trajectory(tmp_path: Path, name: str, **fields) -> Path:
    from rwsdk.core.trajectory import RobotTrajectory
    from rwsdk.io.native import save
    from rwsdk.retargeting import get_embodiment

    emb = get_embodiment("panda")
    lo, hi = emb.joint_limits()
    names = emb.joint_names
    n = fields.pop("n", 10)
    q = np.tile(np.r_[(lo + hi) / 2, np.full(len(names) - len(lo), 0.02)], (n, 1))
    base = {"timestamps": np.arange(n) / 30.0, "q": q, "gripper": np.zeros(n)}
    base.update(fields)
    path = tmp_path / f"{name}.npz"
    save(RobotTrajectory("panda", tuple(names), **base), path)
    return path


def _render(path: Path, out: Path) -> subprocess.CompletedProcess:
    args = [sys.executable, "-m", "rwsdk", "render", str(path), "--out", str(out), "--gl", "osmesa", "--no-progress"]
    return subprocess.run(args, capture_output=True, text=True, timeout=300)


def test_render_refuses_trajectories_no_robot_could_play(tmp_path: Path) -> None:
    pytest.importorskip("rwsdk_arms")
    n = 10
    cases = {
        "q_huge": ({"q": np.full((n, 9), 1e300)}, "trajectory.q[panda_joint1]"),
        "q_100rad": ({"q": np.full((n, 9), 100.0)}, "within ["),
        "gripper_5": ({"gripper": np.full(n, 5.0)}, "trajectory.gripper"),
        "sparse_time": ({"timestamps": np.arange(n) * 1e6}, "at most 3600 s"),
        "no_frame": ({"n": 0, "timestamps": np.zeros(0), "q": np.zeros((0, 9)), "gripper": np.zeros(0)}, "0 frames"),
        "base_pose_x": ({"metadata": {"base_pose": "x"}}, "base_pose']: expected a finite (4, 4) pose, got 'x'"),
    }
    for name, (fields, match) in cases.items():
        p = _render(_panda_trajectory(tmp_path, name, **fields), tmp_path / f"{name}.mp4")
        err = p.stderr.strip().splitlines()
        assert p.returncode == 1 and len(err) == 1 and match in err[0], (name, p.returncode, err)
        assert not (tmp_path / f"{name}.mp4").exists()
    (tmp_path / "folder.mp4").mkdir()
    p = _render(_panda_trajectory(tmp_path, "ok"), tmp_path / "folder.mp4")
    want = f"rwsdk render: error: --out: expected a video file path (not an existing folder), got {tmp_path / 'folder.mp4'}"
    assert p.returncode == 1 and p.stderr.strip().splitlines() == [f"{want} is a folder"]


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--speed", "1e9"], "--speed"),
        (["--speed", "1e-9"], "--speed"),
        (["--mode", "bogus"], "no episode was replayed"),
    ],
)
def test_replay_that_replays_nothing_exits_non_zero(capsys, args: list[str], match: str) -> None:
    pytest.importorskip("rwsdk_mujoco")
    one_line_error(capsys, ["replay", "--generate", "1", "--embodiment", "panda", *args], match)


def test_retarget_of_overflowing_or_degenerate_keypoints_exits_non_zero(tmp_path: Path, capsys) -> None:
    pytest.importorskip("rwsdk_arms")
    from dataclasses import replace

    from rwsdk.io.native import save
    from rwsdk.synthetic import generate_pick_and_place

    demo = generate_pick_and_place(seed=0)
    hand = demo.hands[0]
    save(demo.replace(hands=(replace(hand, keypoints=hand.keypoints * 1e300),)), tmp_path / "big.npz")
    one_line_error(capsys, ["retarget", str(tmp_path / "big.npz"), "--embodiment", "panda"], "within 1000 m")
    save(demo.replace(hands=(replace(hand, keypoints=np.zeros_like(hand.keypoints)),)), tmp_path / "zero.npz")
    out = tmp_path / "out"
    code = rwsdk_main(["retarget", str(tmp_path / "zero.npz"), "--embodiment", "panda", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1 and "NaN or inf" in err[0], err
    assert not (out / "panda" / "trajectory.npz").exists()  # nothing non-finite is written as a result


def test_native_embedded_mesh_with_a_huge_empty_faces_array(tmp_path: Path, capsys) -> None:
    """Found by tests/fuzz_corpus.py (seed 2): faces of shape (1e12, 0) hold 0 bytes, pass the size check, and
    trimesh looped over them for hours; the mesh arrays are now checked first."""
    import rwsdk

    src = rwsdk.save(rwsdk.generate_pick_and_place(0, duration=1.0), tmp_path / "demo.npz")
    out = tmp_path / "faces.npz"
    with zipfile.ZipFile(src) as z, zipfile.ZipFile(out, "w") as dst:
        for name in z.namelist():
            data = z.read(name)
            if name.endswith("mesh_faces.npy"):
                b = io.BytesIO()
                np.save(b, np.zeros((10**12, 0), dtype=np.int64))
                data = b.getvalue()
            dst.writestr(name, data)
    one_line_error(capsys, ["inspect", str(out), "--reader", "native"], "mesh_faces: expected (F, 3) integers")


def test_a_fifo_inside_a_recording_folder_never_hangs(tmp_path: Path) -> None:
    """A folder reader opens the files inside it: an Aria MPS CSV that is a FIFO is refused, sniffed or named."""
    rec = tmp_path / "aria"
    shutil.copytree(DATA / "aria_mps", rec)
    for csv in rec.glob("*.csv"):
        csv.unlink()
        os.mkfifo(csv)
    for reader in (["--reader", "aria_mps"], []):
        args = [sys.executable, "-m", "rwsdk", "inspect", str(rec), *reader]
        p = subprocess.run(args, capture_output=True, text=True, timeout=120)  # a hang is a TimeoutExpired failure
        assert p.returncode not in (0, 3) and len(p.stderr.strip().splitlines()) == 1, p.stderr


@pytest.mark.parametrize("reader", ["hoi_npz", "smplh_joints", "hamer_wilor"])
def test_npz_readers_refuse_huge_headers_before_allocation(tmp_path: Path, capsys, reader: str) -> None:
    path = tmp_path / "huge.npz"
    with zipfile.ZipFile(path, "w") as z:
        for name in ("fps.npy",) if reader == "hoi_npz" else ("fps.npy", "joints.npy", "frame.npy", "keypoints.npy"):
            z.writestr(name, huge_npy())
    one_line_error(capsys, ["inspect", str(path), "--reader", reader], "over th")  # hoi_npz: its own frame limit
