"""Helpers of the conformance tests: plugin distributions written to a temporary site directory, sample inputs.

Imported as ``import conformance_helpers`` (a uniquely named module, never a conftest import).
"""

from __future__ import annotations

import functools
import textwrap
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "tests" / "data"
TACO = REPO / "plugins" / "rwsdk-readers" / "tests" / "data" / "hoi_taco" / "taco_20231104_010.npz"


def _first_party_dists() -> tuple[str, ...]:
    """rwsdk and every distribution whose project lives under embodiments/ or plugins/ of this repository."""
    import tomllib

    names = ["rwsdk"]
    for pp in sorted([*REPO.glob("embodiments/*/pyproject.toml"), *REPO.glob("plugins/*/pyproject.toml")]):
        with pp.open("rb") as fh:
            names.append(tomllib.load(fh)["project"]["name"])
    return tuple(names)


FIRST_PARTY_DISTS = _first_party_dists()

KNOWN_FAILURES: dict[tuple[str, str], str] = {}
"""(plugin, check id) -> reason, for first-party defects reported to the lead and not fixed yet (strict xfail)."""


def make_dist(
    site: Path, dist: str, modules: dict[str, str], entry_points: dict[str, dict[str, str]], version: str = "0.1"
) -> None:
    """Write a real distribution (modules + ``dist-info`` with ``entry_points.txt``) into ``site``."""
    for mod, src in modules.items():
        (site / f"{mod}.py").write_text(textwrap.dedent(src))
    info = site / f"{dist.replace('-', '_')}-{version}.dist-info"
    info.mkdir(exist_ok=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: {version}\n")
    lines = []
    for group, eps in entry_points.items():
        lines.append(f"[{group}]")
        lines += [f"{k} = {v}" for k, v in eps.items()]
    (info / "entry_points.txt").write_text("\n".join(lines) + "\n")


def bvh_frames(path: Path) -> int:
    """Frame count stated in a BVH file's MOTION header (``Frames: N``)."""
    for line in path.read_text().splitlines():
        if line.strip().startswith("Frames:"):
            return int(line.split(":")[1])
    raise ValueError(f"{path}: no Frames: line")


def gappy_keypoints(out_dir: Path, gaps: tuple[int, ...] = (5, 6, 7, 100, 300)) -> tuple[Path, int, int]:
    """A copy of the bundled MediaPipe keypoint sample with every keypoint of frames ``gaps`` NaN (missing).

    Returns (path, frames, valid frames)."""
    kp = np.load(REPO / "rwsdk" / "samples" / "mediapipe_right_hand" / "right_hand_keypoints.npy")
    kp = kp.copy()
    kp[list(gaps)] = np.nan
    out = out_dir / "right_hand_keypoints.npy"
    np.save(out, kp)
    return out, len(kp), len(kp) - len(gaps)


def gappy_native(out_dir: Path) -> tuple[Path, int, int]:
    """The synthetic demo saved natively with frames 10..19 of the right hand missing (NaN, invalid)."""
    import dataclasses

    import rwsdk

    demo = rwsdk.generate_pick_and_place(0)
    h = demo.hands[0]
    valid = np.asarray(h.valid, bool).copy()
    valid[10:20] = False
    kp = np.asarray(h.keypoints, float).copy()
    kp[10:20] = np.nan
    wrist = None if h.wrist_pose is None else np.where(valid[:, None, None], h.wrist_pose, np.nan)
    conf = None if h.confidence is None else np.where(valid, h.confidence, 0.0)
    hand = dataclasses.replace(h, valid=valid, keypoints=kp, wrist_pose=wrist, confidence=conf)
    demo = dataclasses.replace(demo, hands=(hand,))
    path = rwsdk.save(demo, out_dir / "gappy.npz")
    return path, demo.num_frames, int(valid.sum())


@functools.cache
def reader_samples(tmp: str) -> dict[str, list[dict]]:
    """Sample inputs of the first-party readers, with frame counts stated from the files themselves."""
    d = Path(tmp)
    mp, mp_n, mp_valid = gappy_keypoints(d)
    nat, nat_n, nat_valid = gappy_native(d)
    bvh = DATA / "bvh_cmu" / "131_01.bvh"
    aria = DATA / "aria_mps"
    return {
        "native": [{"path": nat, "frames": nat_n, "valid_frames": {"hand:right": nat_valid}}],
        "mediapipe": [{"path": mp, "frames": mp_n, "valid_frames": {"hand:right": mp_valid}}],
        "bvh": [{"path": bvh, "frames": bvh_frames(bvh)}],
        "hot3d": [{"path": DATA / "hot3d" / "P0003_c701bd11"}],
        "aria_mps": [{"path": aria / "wrist_and_palm_poses.csv"}, {"path": aria / "hand_tracking_results_v1.csv"}],
        "hoi_npz": [{"path": TACO, "frames": 135, "valid_frames": {"hand:right": 135, "object:roller": 135}}],
    }


KNOWN_DIST_FAILURES: dict[tuple[str, str], str] = {}
"""(distribution, check id) -> reason, for every plugin of a distribution (non-strict xfail: results that depend on
what else ran in the process)."""


@functools.cache
def _first_party_report(kind: str, name: str, tmp: str):
    from rwsdk.conformance import run_checks
    from rwsdk.errors import PluginError

    samples = reader_samples(tmp).get(name, []) if kind == "reader" else []
    try:
        return run_checks(name, kind, samples=samples, seed=0, samples_n=40)
    except PluginError as exc:  # reported once, by test_first_party_plugin_loads
        return exc


def first_party_report(kind: str, name: str, tmp: str):
    """The Report of a first-party plugin (seed 0, 40 samples), computed once per session; a PluginError when it
    does not load. ``tmp`` (the folder for the readers' gappy samples) only matters to readers."""
    return _first_party_report(kind, name, tmp if kind == "reader" else "")
