"""npz / HDF5 / LeRobot episodes of a hand, a humanoid and an arm + hand composite: the exporters read the joint
units from the model files of each embodiment's posed model (``posed_model``, which every kind offers)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from kind_demos import KINDS, kind_episode_parts
from rwsdk_export import Episode

import rwsdk

h5py = pytest.importorskip("h5py")
pq = pytest.importorskip("pyarrow.parquet")
pytest.importorskip("pinocchio")

# units per column, from the model files: the Allegro's 16 revolute joints; G1's 29 revolute joints then its
# floating base (x, y, z [m], unit quaternion); the UR5e's 6 hinges then the Inspire's 12 hinges
EXPECTED_UNITS = {
    "allegro-right": ["rad"] * 16,
    "g1": ["rad"] * 29 + ["m"] * 3 + ["1"] * 4,
    "ur5e-inspire-right": ["rad"] * 18,
}


def _episode(embodiment: str) -> Episode:
    demo, traj = kind_episode_parts(embodiment)
    return Episode(f"{KINDS[embodiment]}__{embodiment}", demo, traj)


@pytest.mark.parametrize("embodiment", sorted(KINDS))
def test_every_exporter_writes_the_kind(embodiment: str, tmp_path) -> None:
    import warnings

    from rwsdk_export.episode import joint_units

    ep = _episode(embodiment)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no column of a known kind is left "unknown"
        units = joint_units(ep)
    assert units == EXPECTED_UNITS[embodiment]
    n, cols = ep.trajectory.q.shape
    out = rwsdk.get_plugin("exporter", "npz").export([ep], tmp_path / "npz")
    with np.load(out / f"{ep.episode_id}.npz", allow_pickle=False) as z:
        np.testing.assert_array_equal(z["q"], ep.trajectory.q)
        assert list(z["joint_units"]) == units and str(z["embodiment"]) == embodiment
        np.testing.assert_allclose(z["ee_pos"], ep.trajectory.ee_poses[:, :3, 3])
    path = rwsdk.get_plugin("exporter", "hdf5").export([ep], tmp_path / "d.hdf5")
    with h5py.File(path, "r") as f:
        env = json.loads(f["data"].attrs["env_args"])
        assert env["embodiments"][embodiment]["joint_units"] == units
        np.testing.assert_array_equal(f["data/demo_0/states"][()], ep.trajectory.q)
    root = rwsdk.get_plugin("exporter", "lerobot").export([ep], tmp_path / "lerobot")
    info = json.loads((root / "meta/info.json").read_text())
    assert json.loads((root / "meta/rwsdk.json").read_text())["joint_units"] == units
    assert info["features"]["observation.state"]["names"] == list(ep.trajectory.joint_names)
    state = np.array(pq.read_table(root / "data/chunk-000/file-000.parquet").column("observation.state").to_pylist())
    assert state.shape == (n, cols)
    np.testing.assert_allclose(state, ep.trajectory.q, atol=1e-5)
