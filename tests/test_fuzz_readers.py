"""Fuzzing the first-party readers with malformed copies of real files: truncated, lines dropped / duplicated /
swapped (reversed timestamps), cells replaced by NaN, inf, huge or non-numeric values. Every read either raises
an rwsdk.errors error or returns a validated HOIDemo; never another exception, never a hang."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rwsdk.errors import RwsdkError

DATA = Path(__file__).resolve().parent / "data"
SETTINGS = settings(max_examples=80, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
CELLS = st.sampled_from(["nan", "NaN", "inf", "-inf", "1e309", "", "abc", "0x10", "-1", "1e-320", " ", "1,2"])


def _reader(name: str):
    pytest.importorskip("rwsdk_readers", reason="rwsdk-readers (plugins/rwsdk-readers) is not installed")
    from rwsdk.plugins.registry import get_plugin

    return get_plugin("reader", name)


def _outcome(reader, path: Path) -> str:
    try:
        demo = reader.read(path)
    except RwsdkError:
        return "typed error"
    assert demo.num_frames >= 1
    return "read"


def _bvh_short(tmp: Path, frames: int = 40) -> Path:
    """The CMU sample cut to its first ``frames`` frames (header count fixed): a valid, fast input."""
    lines = (DATA / "bvh_cmu" / "131_01.bvh").read_text().splitlines()
    m = lines.index("MOTION")
    out = lines[: m + 1] + [f"Frames: {frames}"] + lines[m + 2 : m + 3 + frames]
    p = tmp / "short.bvh"
    p.write_text("\n".join(out) + "\n")
    return p


def _mutate(lines: list[str], data: st.DataObject, first: int) -> list[str]:
    lines = list(lines)
    for _ in range(data.draw(st.integers(1, 3), label="edits")):
        op = data.draw(st.sampled_from(["drop", "dup", "swap", "cell", "cut"]), label="op")
        i = data.draw(st.integers(first, len(lines) - 1), label="line")
        if op == "drop" and len(lines) > first + 1:
            del lines[i]
        elif op == "dup":
            lines.insert(i, lines[i])
        elif op == "swap":
            j = data.draw(st.integers(first, len(lines) - 1), label="other")
            lines[i], lines[j] = lines[j], lines[i]
        elif op == "cell":
            sep = "," if "," in lines[i] else " "
            cells = lines[i].split(sep)
            cells[data.draw(st.integers(0, len(cells) - 1), label="cell")] = data.draw(CELLS, label="value")
            lines[i] = sep.join(cells)
        elif op == "cut":
            lines[i] = lines[i][: data.draw(st.integers(0, len(lines[i])), label="cut")]
            lines = lines[: i + 1]
    return lines


@SETTINGS
@given(data=st.data())
def test_fuzz_bvh(tmp_path_factory, data):
    reader = _reader("bvh")
    tmp = tmp_path_factory.mktemp("bvh")
    src = _bvh_short(tmp)
    lines = src.read_text().splitlines()
    p = tmp / "fuzz.bvh"
    p.write_text("\n".join(_mutate(lines, data, 0)) + "\n")
    _outcome(reader, p)


@pytest.mark.parametrize("name", ["wrist_and_palm_poses.csv", "hand_tracking_results_v1.csv"])
@SETTINGS
@given(data=st.data())
def test_fuzz_aria_csv(tmp_path_factory, name, data):
    reader = _reader("aria_mps")
    lines = (DATA / "aria_mps" / name).read_text().splitlines()
    tmp = tmp_path_factory.mktemp("aria")
    p = tmp / name
    p.write_text("\n".join(_mutate(lines, data, 0)) + "\n")
    _outcome(reader, p)


ARRAYS = st.one_of(
    st.tuples(st.integers(1, 6), st.just(21), st.just(3)).map(lambda s: ("float", s)),
    st.tuples(st.integers(0, 4), st.integers(0, 30), st.integers(0, 5)).map(lambda s: ("float", s)),
    st.tuples(st.integers(1, 4), st.just(21), st.just(3)).map(lambda s: ("int", s)),
    st.tuples(st.integers(1, 4), st.just(21), st.just(3)).map(lambda s: ("complex", s)),
    st.tuples(st.integers(1, 4), st.just(21), st.just(3)).map(lambda s: ("str", s)),
)


@SETTINGS
@given(
    spec=ARRAYS, poison=st.sampled_from([None, np.nan, np.inf, -np.inf, 1e300]), frac=st.floats(0, 1), seed=st.integers(0, 2**16)
)
def test_fuzz_mediapipe_keypoint_arrays(tmp_path_factory, spec, poison, frac, seed):
    reader = _reader("mediapipe")
    kind, shape = spec
    rng = np.random.default_rng(seed)
    a = rng.uniform(-0.2, 0.2, shape)
    if poison is not None and a.size:
        mask = rng.random(shape) < frac
        a[mask] = poison
    arr = {"float": a, "int": (a * 100).astype(int) if np.isfinite(a).all() else a, "complex": a + 1j, "str": a.astype(str)}[kind]
    p = tmp_path_factory.mktemp("mp") / "right_hand_keypoints.npy"
    np.save(p, arr)
    _outcome(reader, p)


@SETTINGS
@given(cut=st.integers(0, 4096), garbage=st.binary(min_size=0, max_size=256))
def test_fuzz_mediapipe_truncated_npy(tmp_path_factory, cut, garbage):
    reader = _reader("mediapipe")
    raw = (
        Path(__file__).resolve().parents[1] / "rwsdk" / "samples" / "mediapipe_right_hand" / "right_hand_keypoints.npy"
    ).read_bytes()
    p = tmp_path_factory.mktemp("mpt") / "right_hand_keypoints.npy"
    p.write_bytes(raw[: min(cut, len(raw) - 1)] + garbage)
    _outcome(reader, p)


HOI_TACO = Path(__file__).resolve().parents[1] / "plugins" / "rwsdk-readers" / "tests" / "data" / "hoi_taco"


def _hoi_small(tmp: Path, frames: int = 4) -> dict[str, np.ndarray]:
    """The first frames of the bundled TACO take (hoi_npz layout), with its mesh beside ``tmp``'s files."""
    with np.load(HOI_TACO / "taco_20231104_010.npz") as z:
        a = {k: z[k] for k in ("fps", "up_axis", "object_names", "object_meshes")}
        a["right_mano_verts"] = z["right_mano_verts"][:frames]
        a["object_poses"] = z["object_poses"][:, :frames]
    (tmp / "roller.obj").write_bytes((HOI_TACO / "roller.obj").read_bytes())
    return a


@SETTINGS
@given(cut=st.integers(0, 200_000), garbage=st.binary(min_size=0, max_size=256))
def test_fuzz_hoi_npz_truncated(tmp_path_factory, cut, garbage):
    reader = _reader("hoi_npz")
    tmp = tmp_path_factory.mktemp("hoi")
    np.savez(tmp / "src.npz", **_hoi_small(tmp))
    raw = (tmp / "src.npz").read_bytes()
    p = tmp / "take.npz"
    p.write_bytes(raw[: min(cut, len(raw) - 1)] + garbage)
    _outcome(reader, p)


HOI_VALUES = st.sampled_from(["nan", "inf", "huge", "str", "int", "empty", "drop", "scalar", "1d", "object"])


@SETTINGS
@given(
    key=st.sampled_from(["fps", "up_axis", "right_mano_verts", "object_names", "object_poses", "object_meshes"]),
    how=HOI_VALUES,
    seed=st.integers(0, 2**16),
)
def test_fuzz_hoi_npz_keys(tmp_path_factory, key, how, seed):
    reader = _reader("hoi_npz")
    tmp = tmp_path_factory.mktemp("hoik")
    a = _hoi_small(tmp)
    rng = np.random.default_rng(seed)
    v = np.asarray(a[key])
    if how == "drop":
        del a[key]
    elif how == "object":
        a[key] = np.array([None], dtype=object)
    elif how == "str":
        a[key] = v.astype(str)
    elif how == "empty":
        a[key] = v.reshape(-1)[:0]
    elif how == "scalar":
        a[key] = np.array(1.0)
    elif how == "1d":
        a[key] = rng.normal(size=7)
    elif v.dtype.kind == "f":
        w = v.astype(np.float64).copy()
        flat = w.reshape(-1)
        i = rng.integers(0, flat.size) if flat.size else None
        if i is not None:
            flat[i] = {"nan": np.nan, "inf": np.inf, "huge": 1e300, "int": 3.0}[how]
        a[key] = w.astype(int) if how == "int" else w
    p = tmp / "take.npz"
    np.savez(p, **a)  # object arrays are written as pickles, which the reader must refuse
    _outcome(reader, p)
