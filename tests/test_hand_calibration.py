"""The hand template's self-calibration (rwsdk.templates.hand_calibrate) against the first-party hands' hand-tuned specs.

From each first-party model file alone (Allegro URDF; Inspire, Ability MJCF; Shadow's assembled MJCF) the calibration
must propose the shipped palm frame and wrist rotation (within 1 deg), a wrist point within 15 mm and a scale within
0.03 of the shipped ones, fingertip points within 1 mm of the shipped ones, and on the 621 real frames a fingertip error
at most 1.1x the hand-tuned spec's (measured: Allegro 7.97 / 7.87 mm, Inspire 21.04 / 20.10, Ability 17.14 / 16.68,
Shadow 6.06 / 6.25).
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import numpy as np
import pytest

from rwsdk.templates.hand_calibrate import HUMAN_MIDDLE, HUMAN_PALM, calibrate
from rwsdk.templates.hand_scan import HandScan, scan_hand

KEYPOINTS = Path(__file__).parents[1] / "embodiments/rwsdk-hands/tests/data/mediapipe_right_hand/right_hand_keypoints.npy"
HANDS = ("allegro-right", "allegro-left", "inspire-right", "inspire-left", "ability-right", "ability-left", "shadow-right")


def test_human_reference_lengths_are_the_bundled_recordings() -> None:
    kp = np.load(KEYPOINTS)
    assert kp.shape == (621, 21, 3)
    palm = np.median(np.linalg.norm(kp[:, 9] - kp[:, 0], axis=-1))
    middle = np.median(sum(np.linalg.norm(kp[:, i + 1] - kp[:, i], axis=-1) for i in (9, 10, 11)))
    assert palm == pytest.approx(HUMAN_PALM, abs=0.0005) and middle == pytest.approx(HUMAN_MIDDLE, abs=0.0005)


@functools.cache
def _first_party(name: str):
    """(embodiment, scan of its model file read by the template's own readers) or a skip reason."""
    hands = pytest.importorskip("rwsdk_hands")
    from rwsdk.embodiments.hand.mjcf_assemble import assemble
    from rwsdk.embodiments.model_source import resolve
    from rwsdk.errors import MissingDependencyError
    from rwsdk.templates.hand_tree import from_mjmodel, from_urdf
    from rwsdk.templates.mjcf_files import compile_tree, read_mjcf
    from rwsdk.templates.urdf_scan import parse_urdf, resolve_mesh

    emb = hands.load_embodiment(name)
    sd = emb.side_spec
    try:
        path, _ = resolve(sd.model)
    except MissingDependencyError as exc:
        return str(exc)
    path = Path(path)
    if sd.model.format == "urdf":
        robot = parse_urdf(path.read_text(), path)
        share = [p for p in path.parents if p.name == "robots"][0].parent

        def mesh(uri: str) -> Path:
            return resolve_mesh(uri, path.parent, [share], path)[0]

        tree = from_urdf(robot, path, mesh)
    elif sd.assemble is not None:  # Shadow: the wheel's fragments, flattened as rwsdk-hands does (absolute meshdir)
        import mujoco

        flat = assemble(path, sd.assemble)
        tree = from_mjmodel(mujoco.MjModel.from_xml_path(str(flat)), flat)
    else:
        text, _, files = read_mjcf(path)  # the template's confined reader
        tree = compile_tree(path, text, files)
    return emb, scan_hand(tree, path)


def _get(name: str) -> tuple[object, HandScan]:
    got = _first_party(name)
    if isinstance(got, str):
        pytest.skip(f"{name}: {got}")
    return got


@pytest.mark.parametrize("name", HANDS)
def test_calibration_proposes_the_shipped_palm_wrist_and_scale(name: str) -> None:
    emb, scan = _get(name)
    sd = emb.side_spec
    cal = calibrate(scan, emb.side)
    assert cal.palm == sd.palm_frame
    dR = cal.wrist_rotation.T @ sd.wrist[:3, :3]
    assert np.degrees(np.arccos(np.clip((np.trace(dR) - 1) / 2, -1, 1))) < 1.0, cal.evidence
    assert np.linalg.norm(cal.wrist_xyz - sd.wrist[:3, 3]) < 0.015, cal.evidence
    assert abs(cal.scaling - emb.spec.scaling) <= 0.03 and cal.flexion > 0.9
    # the fingertip points: the same physical points as the shipped spec's (q = 0, palm frame)
    k = emb.kinematics
    shipped = emb.points(np.zeros((1, k.n)))[0, emb.tip_indices]
    ours = np.array([scan.tree.in_link(p.frame, p.xyz[None], cal.palm)[0] for p in scan.points.values()])
    assert [emb.side_spec.points[i].finger for i in emb.tip_indices] == list(scan.points)
    assert np.abs(ours - shipped).max() < 0.001


@functools.cache
def _demo():
    import rwsdk

    return rwsdk.load_demo(KEYPOINTS, reader="mediapipe")


@pytest.mark.parametrize("name", [h for h in HANDS if h.endswith("-right")])
def test_calibration_fingertip_error_on_real_frames_is_within_10_percent_of_the_hand_tuned(name: str) -> None:
    from rwsdk.embodiments.hand import HandEmbodiment

    emb, scan = _get(name)
    cal = calibrate(scan, "right")
    sp, sd = emb.spec, emb.side_spec
    proposed = dataclasses.replace(sp, scaling=cal.scaling, sides={**sp.sides, "right": dataclasses.replace(sd, wrist=cal.wrist)})
    err = {}
    for label, spec in (("shipped", sp), ("proposed", proposed)):
        traj = HandEmbodiment(spec, "right").retarget(_demo(), hand="right")
        err[label] = traj.metadata["hand_metrics"]["fingertip_err_mean_m"]
    assert err["proposed"] <= 1.1 * err["shipped"], err


def test_the_wrong_side_is_refused() -> None:
    from rwsdk.errors import ValidationError

    _, scan = _get("inspire-right")
    with pytest.raises(ValidationError, match="left hand"):
        calibrate(scan, "left")
