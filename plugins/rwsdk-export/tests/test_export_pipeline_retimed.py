"""`rwsdk run` retimes arm trajectories by default (``[retarget] retime``, as ``rwsdk replay``): a demo too fast for
Panda's joints (seed 1 at speed 2) is replayed, rendered and exported with the trajectory's frames, each mapped back
to the demo's clock; ``retime = false`` keeps the demo's frames."""

from __future__ import annotations

import json
import os

os.environ.setdefault("MUJOCO_GL", "egl")

from pathlib import Path

import numpy as np
import pytest

import rwsdk
from rwsdk.errors import FileFormatError
from rwsdk.io.native import load_trajectory, save

pq = pytest.importorskip("pyarrow.parquet")
h5py = pytest.importorskip("h5py")

TOML = """
[input]
folder = "demos"
[retarget]
embodiments = ["panda"]
{retime}
[render]
cameras = ["third_person"]
width = 32
height = 24
[export]
formats = ["npz", "hdf5", "lerobot"]
out = "{out}"
lerobot = {{ video_codec = "h264" }}
"""


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    if os.environ.get("MUJOCO_GL") not in ("egl", "osmesa"):
        pytest.skip(f"[render] needs MUJOCO_GL=egl/osmesa; it is {os.environ.get('MUJOCO_GL')!r}")
    root = tmp_path_factory.mktemp("retimed_run")
    (root / "demos").mkdir()
    save(rwsdk.generate_pick_and_place(seed=1, speed=2), root / "demos" / "fast.npz")
    return root


def _run(folder: Path, out: str, retime: str) -> dict:
    from rwsdk_export.pipeline import load_config, run_pipeline

    p = folder / f"{out}.toml"
    p.write_text(TOML.format(retime=retime, out=out))
    cfg = load_config(p)
    return run_pipeline(cfg, progress=False)


def test_run_retimes_replays_and_exports(folder):
    summary = _run(folder, "out_retimed", "")  # the default
    assert summary["done"] == 1 and summary["failed"] == 0
    assert summary["episodes_kept"] == summary["episodes_retimed"] == 1
    out = folder / "out_retimed"
    unit = json.loads((out / "work/fast__panda/unit.json").read_text())
    (e,) = unit["episodes"]
    assert e["retime"]["retimed"] and e["success"], e
    demo_frames = e["retime"]["source_frames"]
    traj = load_trajectory(out / "work/fast__panda" / f"{e['episode_id']}.traj.npz")
    m = traj.num_frames
    assert m > demo_frames and e["report"]["frames"] == m  # the replay ran every retimed frame
    src = np.asarray(traj.metadata["source_time"])
    assert src.shape == (m,)
    with np.load(out / "work/fast__panda" / f"{e['episode_id']}.frames.npz") as z:
        assert z["third_person"].shape == (m, 24, 32, 3)
    with np.load(out / "export/npz" / f"{e['episode_id']}.npz", allow_pickle=False) as z:
        assert z["q"].shape[0] == m
        np.testing.assert_array_equal(z["source_time"], src)
    with h5py.File(out / "export/hdf5/panda.hdf5", "r") as f:
        g = f["data/demo_0"]
        assert bool(g.attrs["retimed"]) and g["obs/third_person_image"].shape[0] == m
    ds = out / "export/lerobot/panda"
    rows = pq.read_table(ds / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    assert rows[0]["length"] == m and rows[0]["rwsdk/retimed"] is True and rows[0]["rwsdk/source_frames"] == demo_frames
    # observation.state is the simulated replay's q (recorded by the run), the planned trajectory is the action
    assert json.loads((ds / "meta/rwsdk.json").read_text())["state_source"] == "replay"
    with np.load(out / "work/fast__panda" / f"{e['episode_id']}.state.npz") as z:
        sim_q, cam = z["q"], z["camera/third_person/pose"]
    data = pq.read_table(ds / "data/chunk-000/file-000.parquet")
    np.testing.assert_allclose(np.array(data.column("observation.state").to_pylist()), sim_q, atol=1e-5)
    np.testing.assert_allclose(np.array(data.column("action").to_pylist())[:-1, :-1], traj.q[1:], atol=1e-5)
    assert cam.shape == (m, 4, 4) and "observation.camera.third_person.extrinsics" in data.column_names


def test_run_without_retime_keeps_the_demo_frames(folder):
    summary = _run(folder, "out_plain", "retime = false")
    assert summary["done"] == 1 and summary["episodes_retimed"] == 0
    out = folder / "out_plain"
    (e,) = json.loads((out / "work/fast__panda/unit.json").read_text())["episodes"]
    traj = load_trajectory(out / "work/fast__panda" / f"{e['episode_id']}.traj.npz")
    assert "source_time" not in traj.metadata and "retime" not in traj.metadata
    demo = rwsdk.generate_pick_and_place(seed=1, speed=2)
    assert traj.num_frames == demo.num_frames
    with np.load(out / "export/npz" / f"{e['episode_id']}.npz", allow_pickle=False) as z:
        np.testing.assert_array_equal(z["source_time"], z["timestamps"])


def test_retime_must_be_a_bool(tmp_path):
    from rwsdk_export.pipeline import load_config

    p = tmp_path / "bad.toml"
    p.write_text('[input]\nfolder = "x"\n[retarget]\nembodiments = ["panda"]\nretime = "yes"\n[export]\nout = "o"\n')
    with pytest.raises(FileFormatError, match="'retime'"):
        load_config(p)


def test_only_embodiments_that_declare_retime_are_retimed():
    """The pipeline asks for ``retime`` from the embodiments that declare the capability (arms), never probes."""
    from rwsdk.plugins import has_capability

    assert has_capability(rwsdk.get_embodiment("panda"), "retime")
    assert "retime" in rwsdk.get_embodiment("panda").info()["capabilities"]
    assert not has_capability(rwsdk.get_embodiment("g1"), "retime")  # a humanoid: retargeted as before
    assert not has_capability(rwsdk.get_embodiment("allegro-right"), "retime")
