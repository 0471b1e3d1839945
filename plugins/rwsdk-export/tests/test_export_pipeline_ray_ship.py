"""The Ray backend's shipping without Ray: a task body run on shipped bytes, and the driver landing its result."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from rwsdk_export.pipeline.ray_backend import land, read_input, run_batch
from rwsdk_export.pipeline.work import run_unit

import rwsdk
from rwsdk.errors import ValidationError
from rwsdk.io.native import load_demo, save

SHARED = {"reader": None, "augment": [], "simulator": "mujoco", "mode": "auto", "keep_failed": False, "render": None,
          "retime": True, "resolve_penetration": False}  # fmt: skip


def test_shipped_unit_lands_like_a_local_one(tmp_path: Path):
    src = tmp_path / "demos"
    src.mkdir()
    save(rwsdk.generate_pick_and_place(seed=0), src / "pp0.npz")
    (src / "bad.npz").write_bytes(b"not a zip")
    driver = str(src / "pp0.npz")
    # the task sees only bytes: its copy lives in its own scratch folder
    out = run_batch(SHARED, [("pp0.npz", "panda", driver, 0), ("bad.npz", "panda", str(src / "bad.npz"), 1)],
                    read_input(src / "pp0.npz"), read_input(src / "bad.npz"))  # fmt: skip
    (rec, files), (bad, none) = out
    assert rec["status"] == "done" and rec["demo"] == driver and rec["unit"] == "pp0__panda"
    assert bad["status"] == "failed" and bad["stage"] == "read" and none == {}
    assert str(src / "bad.npz") in bad["error"] and "rwsdk_ray_" not in bad["error"]  # names the driver's file
    assert json.loads(files["unit.json"])["demo"] == driver
    work = tmp_path / "out" / "work"
    assert land(work, rec, files) and not land(work, rec, files)  # landed once; a second copy is refused
    assert sorted(p.name for p in work.iterdir()) == ["pp0__panda"]  # no staging left
    ep = rec["episodes"][0]
    assert load_demo(work / "pp0__panda" / f"{ep}.demo.npz").provenance["source"] == driver
    # the same unit run where the file is: the same arrays
    run_unit({**SHARED, "folder": str(src)}, driver, "panda", str(tmp_path / "local"))
    for name in files:
        if name.endswith(".npz"):
            with np.load(work / "pp0__panda" / name) as a, np.load(tmp_path / "local" / "pp0__panda" / name) as b:
                assert sorted(a.files) == sorted(b.files)
                for k in b.files:
                    if k == "__rwsdk__":  # the JSON header: equal but for the solver's wall-clock timings
                        assert _untimed(a[k]) == _untimed(b[k]), name
                    else:
                        assert np.array_equal(a[k], b[k]), (name, k)


def _untimed(header: np.ndarray) -> dict:
    doc = json.loads(bytes(header))
    for key in ("ms_per_frame", "solver_ms_per_frame"):
        doc.get("metadata", {}).pop(key, None)
    return doc


def test_folder_recording_ships_every_file(tmp_path: Path):
    rec = tmp_path / "P0001_x"
    (rec / "sub").mkdir(parents=True)
    (rec / "a.json").write_text("{}")
    (rec / "sub" / "b.bin").write_bytes(b"\x00\x01")
    assert read_input(rec) == {"a.json": b"{}", "sub/b.bin": b"\x00\x01"}


def test_land_refuses_what_is_not_a_unit(tmp_path: Path):
    with pytest.raises(ValidationError, match="plain file name"):
        land(tmp_path, {"unit": "u"}, {"../x": b"", "unit.json": b"{}"})
    with pytest.raises(ValidationError, match=r"unit\.json"):
        land(tmp_path, {"unit": "u"}, {"a.npz": b""})
    with pytest.raises(ValueError):  # a truncated unit.json is not done
        land(tmp_path, {"unit": "u"}, {"unit.json": b'{"unit": '})
    assert list(tmp_path.iterdir()) == []  # nor its staging


def test_unreachable_address_is_named_at_once(tmp_path: Path):
    """Ray retries an unreachable GCS for minutes (over 5 min here); the driver refuses it first."""
    import socket

    pytest.importorskip("ray")
    from rwsdk_export.pipeline.ray_backend import run_ray

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # closed again: nothing listens there
    demo = tmp_path / "pp0.npz"
    demo.write_bytes(b"")
    with pytest.raises(ValidationError, match=f"--address.*127.0.0.1:{port}"):
        run_ray([(demo, "panda")], {**SHARED, "folder": str(tmp_path)}, tmp_path / "work", print, 1, f"127.0.0.1:{port}")
    assert run_ray([], {**SHARED, "folder": str(tmp_path)}, tmp_path / "work", print, 1, f"127.0.0.1:{port}")["tasks"] == 0
