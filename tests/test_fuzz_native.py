"""Fuzzing the native format: truncated / corrupted files and malformed headers always give a typed error,
and a failed save leaves no file (neither the target nor a temporary)."""

from __future__ import annotations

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

SETTINGS = settings(max_examples=60, deadline=2000, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def valid_bytes(tmp_path_factory) -> bytes:
    d = tmp_path_factory.mktemp("native")
    return rwsdk.save(rwsdk.generate_pick_and_place(0, duration=1.0), d / "demo.npz").read_bytes()


def _read(path: Path) -> None:
    try:
        demo = rwsdk.load(path)
    except RwsdkError:
        return
    assert demo.num_frames > 0  # a read that succeeds returns a complete, validated object


@SETTINGS
@given(cut=st.floats(0.0, 0.999))
def test_truncated_native_file_is_a_typed_error(tmp_path, valid_bytes, cut):
    p = tmp_path / "t.npz"
    p.write_bytes(valid_bytes[: int(cut * len(valid_bytes))])
    _read(p)


@SETTINGS
@given(data=st.data())
def test_byte_flips_give_a_typed_error_or_a_valid_demo(tmp_path, valid_bytes, data):
    buf = bytearray(valid_bytes)
    for _ in range(data.draw(st.integers(1, 8))):
        buf[data.draw(st.integers(0, len(buf) - 1))] = data.draw(st.integers(0, 255))
    p = tmp_path / "f.npz"
    p.write_bytes(bytes(buf))
    _read(p)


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
    _read(p)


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
