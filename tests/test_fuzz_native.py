"""Fuzzing the native format: a truncated / corrupted file is a typed error or loads as exactly the demo that
was saved (a loader that swallowed errors and returned a stand-in would fail); a malformed header is a typed
error or loads as a demo that round-trips and holds the edited value; a failed save leaves no file (neither the
target nor a temporary)."""

from __future__ import annotations

import dataclasses
import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rwsdk
from rwsdk.errors import RwsdkError, ValidationError

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def valid_bytes(tmp_path_factory) -> bytes:
    d = tmp_path_factory.mktemp("native")
    return rwsdk.save(rwsdk.generate_pick_and_place(0, duration=1.0), d / "demo.npz").read_bytes()


def same(a: object, b: object, where: str = "demo") -> None:
    """``a`` and ``b`` hold the same data: every dataclass field, array (bit for bit, NaN where NaN), mapping and
    sequence compared recursively; the assertion names the first field that differs."""
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        assert type(a) is type(b), f"{where}: {type(a).__name__} != {type(b).__name__}"
        for f in dataclasses.fields(a):
            same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif hasattr(a, "vertices") and hasattr(a, "faces"):  # a trimesh.Trimesh: its geometry
        same(np.asarray(a.vertices), np.asarray(b.vertices), f"{where}.vertices")
        same(np.asarray(a.faces), np.asarray(b.faces), f"{where}.faces")
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        assert a.shape == b.shape and a.dtype == b.dtype, f"{where}: {a.shape} {a.dtype} != {b.shape} {b.dtype}"
        assert np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"), f"{where}: values differ"
    elif isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), f"{where}: keys {sorted(map(str, a))} != {sorted(map(str, b))}"
        for k in a:
            same(a[k], b[k], f"{where}[{k!r}]")
    elif isinstance(a, (list, tuple)):
        assert isinstance(b, (list, tuple)) and len(a) == len(b), f"{where}: lengths differ"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            same(x, y, f"{where}[{i}]")
    else:
        assert a == b or (a != a and b != b), f"{where}: {a!r} != {b!r}"


@pytest.fixture(scope="module")
def original(tmp_path_factory, valid_bytes):
    p = tmp_path_factory.mktemp("orig") / "demo.npz"
    p.write_bytes(valid_bytes)
    return rwsdk.load(p)


def _read(path: Path, original: object) -> object | None:
    """A typed error (None), or a load equal to ``original`` (bit for bit)."""
    try:
        demo = rwsdk.load(path)
    except RwsdkError:
        return None
    same(demo, original)
    return demo


@SETTINGS
@given(cut=st.floats(0.0, 0.999))
def test_truncated_native_file_is_a_typed_error(tmp_path, valid_bytes, original, cut):
    p = tmp_path / "t.npz"
    p.write_bytes(valid_bytes[: int(cut * len(valid_bytes))])
    with pytest.raises(RwsdkError):  # a cut file is never the whole demo: always a typed error
        rwsdk.load(p)


@SETTINGS
@given(data=st.data())
def test_byte_flips_give_a_typed_error_or_the_saved_demo(tmp_path, valid_bytes, original, data):
    buf = bytearray(valid_bytes)
    for _ in range(data.draw(st.integers(1, 8))):
        buf[data.draw(st.integers(0, len(buf) - 1))] = data.draw(st.integers(0, 255))
    p = tmp_path / "f.npz"
    p.write_bytes(bytes(buf))
    _read(p, original)  # a flip the zip's CRCs do not cover (a date, padding) must not change the data


def _with_header(valid: bytes, header: object) -> bytes:
    out = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(valid)) as src, zipfile.ZipFile(out, "w") as dst:
        for name in src.namelist():
            if name == "__rwsdk__.npy":
                raw = json.dumps(header).encode()
                arr = io.BytesIO()
                np.save(arr, np.frombuffer(raw, dtype=np.uint8))
                dst.writestr(name, arr.getvalue())
            else:
                dst.writestr(name, src.read(name))
    return out.getvalue()


JSON = st.recursive(
    st.none() | st.booleans() | st.integers(-5, 5) | st.text(max_size=5),
    lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=5), c, max_size=3),
    max_leaves=8,
)


@SETTINGS
@given(
    edit=st.dictionaries(
        st.sampled_from(["schema", "schema_version", "hands", "objects", "body", "frame", "fps", "camera", "segments"]),
        JSON,
        min_size=1,
        max_size=3,
    )
)
def test_malformed_header_fields_are_typed_errors(tmp_path, valid_bytes, edit):
    with zipfile.ZipFile(io.BytesIO(valid_bytes)) as z:
        header = json.loads(np.load(io.BytesIO(z.read("__rwsdk__.npy"))).tobytes().decode())
    header.update(edit)
    p = tmp_path / "h.npz"
    p.write_bytes(_with_header(valid_bytes, header))
    try:
        demo = rwsdk.load(p)
    except RwsdkError:
        return
    # accepted: the edit is valid data, so the demo must hold it and survive its own round trip
    if "frame" in edit:  # a header key the demo holds as given (fps is no header key: derived from timestamps)
        assert demo.frame == edit["frame"], (demo.frame, edit["frame"])
    same(rwsdk.load(rwsdk.save(demo, tmp_path / "again.npz")), demo)


def test_header_key_names_are_real(valid_bytes):
    """The header edits above hit real keys: the stored header names the tracks the fuzzer replaces."""
    with zipfile.ZipFile(io.BytesIO(valid_bytes)) as z:
        header = json.loads(np.load(io.BytesIO(z.read("__rwsdk__.npy"))).tobytes().decode())
    assert {"schema", "schema_version", "hands"} <= set(header)


def test_failed_save_leaves_no_file(tmp_path):
    traj_demo = rwsdk.generate_pick_and_place(0, duration=1.0)
    import dataclasses

    bad = dataclasses.replace(traj_demo, provenance={"not json": object()})
    with pytest.raises(ValidationError):
        rwsdk.save(bad, tmp_path / "x.npz")
    assert list(tmp_path.iterdir()) == []


def test_regression_objects_header_not_a_list(tmp_path, valid_bytes):
    with zipfile.ZipFile(io.BytesIO(valid_bytes)) as z:
        header = json.loads(np.load(io.BytesIO(z.read("__rwsdk__.npy"))).tobytes().decode())
    p = tmp_path / "o.npz"
    p.write_bytes(_with_header(valid_bytes, {**header, "objects": "0"}))
    with pytest.raises(RwsdkError):
        rwsdk.load(p)


def test_regression_corrupt_deflate_stream(tmp_path, valid_bytes):
    """Flip bytes inside the compressed keypoints member: the zip directory stays valid, inflating fails."""
    with zipfile.ZipFile(io.BytesIO(valid_bytes)) as z:
        info = z.getinfo("hand0/keypoints.npy")
    start = info.header_offset + 30 + len(info.filename) + len(info.extra) + 40
    buf = bytearray(valid_bytes)
    buf[start : start + 16] = bytes(16)
    p = tmp_path / "z.npz"
    p.write_bytes(bytes(buf))
    with pytest.raises(RwsdkError):
        rwsdk.load(p)
