"""`rwsdk run` with hands on a real grasp: the TACO take (reflected, mesh embedded) through a hand and the arm + hand
composite, contact-aware because the demo has a mesh (the hand's ``contact="auto"``); the exports carry the finger
joints with names and units, and the saved trajectories the contact numbers."""

from __future__ import annotations

import json
import warnings
from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest

import rwsdk

h5py = pytest.importorskip("h5py")
pytest.importorskip("mujoco")
pytest.importorskip("rwsdk_readers")
TAKE = files("rwsdk") / "samples" / "taco_20231104_010" / "taco_20231104_010.npz"

TOML = """
[input]
folder = "demos"
[retarget]
embodiments = ["allegro-right", "ur5e-inspire-right"]
[replay]
keep_failed = true
[export]
formats = ["npz", "hdf5"]
out = "out"
"""


def test_run_retargets_hands_with_contact_and_exports_finger_joints(tmp_path: Path) -> None:
    from rwsdk_export.pipeline.config import load_config
    from rwsdk_export.pipeline.runner import run_pipeline

    from rwsdk.embodiments.hand.reflect import reflected
    from rwsdk.retargeting import get_embodiment

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the reader's mirror-image note: why the take is reflected
        demo = reflected(rwsdk.load_demo(str(TAKE)))
    (tmp_path / "demos").mkdir()
    rwsdk.save(demo, tmp_path / "demos" / "taco.npz")
    (tmp_path / "PIPELINE.toml").write_text(TOML)
    summary = run_pipeline(load_config(tmp_path / "PIPELINE.toml"), progress=False)
    assert not summary["failures"], summary["failures"]
    out = tmp_path / "out"
    for name in ("allegro-right", "ur5e-inspire-right"):
        unit = json.loads((out / "work" / f"taco__{name}" / "unit.json").read_text())
        (ep,) = unit["episodes"]
        traj = rwsdk.load_trajectory(out / "work" / f"taco__{name}" / f"{ep['episode_id']}.traj.npz")
        m = traj.metadata["hand_metrics"]
        assert m["contact_frames"] >= 90  # the hold
        assert m["tip_surface_max_m"] <= 0.005 and m["object_penetration_max_m"] <= 0.002, m
        with np.load(out / "export" / "npz" / f"{ep['episode_id']}.npz") as z:
            names, units = list(z["joint_names"]), list(z["joint_units"])
            assert z["q"].shape[1] == len(names)
        emb = get_embodiment(name)
        hand = emb if name == "allegro-right" else emb.hand
        fingers = list(hand.kinematics.names)
        assert names[-len(fingers) :] == fingers  # the finger joints by name, in the hand's order
        assert len(names) == len(fingers) + (6 if name == "ur5e-inspire-right" else 0)
        assert units == ["rad"] * len(names)  # every finger and arm joint of these models is a hinge
        with h5py.File(out / "export" / "hdf5" / f"{name}.hdf5", "r") as f:
            env = json.loads(f["data"].attrs["env_args"])["embodiments"][name]
            assert env["joint_names"] == names and env["joint_units"] == units
