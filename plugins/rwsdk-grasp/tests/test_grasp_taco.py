"""The grasp estimators on a real grasp (the bundled TACO take) against truth computed from its raw mesh data.

The truth (``hoi_taco/grasp_truth.json``) is made by ``plugins/rwsdk-grasp/tools/grasp_truth.py`` from the
take's MANO vertices and posed roller mesh, not through an estimator; the first test recomputes it.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
from rwsdk_grasp import GestureClassifier, GraspStateObject, hand_features

import rwsdk

ROOT = Path(__file__).resolve().parents[3]
TACO = ROOT / "plugins" / "rwsdk-readers" / "tests" / "data" / "hoi_taco"
TAKE = TACO / "taco_20231104_010.npz"
TOOL = Path(__file__).resolve().parents[1] / "tools" / "grasp_truth.py"
HOT3D = ROOT / "tests" / "data" / "hot3d"

pytestmark = [
    pytest.mark.filterwarnings("ignore::UserWarning"),  # the reader's mirrored-mesh note, gripper_pose's z flip
    pytest.mark.skipif(not TAKE.is_file(), reason=f"TACO take not found at {TAKE}"),
]


def truth() -> dict:
    return json.loads((TACO / "grasp_truth.json").read_text())


@pytest.fixture(scope="module")
def canon() -> rwsdk.HOIDemo:
    if "hoi_npz" not in {r.name for r in rwsdk.list_plugins("reader")}:
        pytest.skip("the hoi_npz reader (rwsdk-readers) is not installed")
    return rwsdk.canonicalize(rwsdk.load_demo(TAKE))[0]


def holds(segments) -> list[tuple[int, int]]:
    return [(s.start, s.end) for s in segments if s.label == "hold"]


def test_truth_file_is_what_the_tool_computes():
    pytest.importorskip("trimesh")
    spec = importlib.util.spec_from_file_location("grasp_truth", TOOL)
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    assert tool.grasp_truth(TAKE) == truth()
    t = truth()
    # what the folder's README says the data shows: contact from ~frame 17-19, the roller moves > 5 mm at 23
    assert t["motion"][0] == 23 and 15 <= t["contact"][0] <= 19 and t["grasp"] == [23, 117]


def test_object_state_finds_the_real_grasp(canon):
    g0, g1 = truth()["grasp"]
    st = GraspStateObject().estimate(canon, side="right")
    ((start, end),) = holds(st.segments)
    assert abs(start - g0) <= 3 and abs(end - g1) <= 3, ((start, end), (g0, g1))
    assert st.object == "roller"
    # without growing over contact (radius 0) the rigid-follow test alone starts 5 frames late
    (late,) = holds(GraspStateObject().estimate(canon, side="right", contact_radius=0.0).segments)
    assert late[0] - g0 >= 4


def test_combined_estimator_segments(canon):
    g0, g1 = truth()["grasp"]
    a = rwsdk.get_plugin("estimator", "robowheel_grasp").estimate(canon, side="right")
    ((start, end),) = holds(a.segments)
    assert abs(start - g0) <= 3 and abs(end - g1) <= 3
    assert a.closure[start:end].min() == 1.0 and a.closure[: start - 3].max() == 0.0


def test_gesture_classifier_against_contact_labels(canon):
    """Confusion matrix on the frames the mesh contact labels (docs/estimators/grasp.md)."""
    labels = np.array(truth()["gesture_labels"])
    m = labels >= 0
    raw = GestureClassifier.from_prototypes().predict(hand_features(canon.hand("right").keypoints))
    C = np.zeros((2, 2), int)
    np.add.at(C, (labels[m], raw[m]), 1)
    assert C.tolist() == [[96, 0], [2, 0]]  # rows: truth whole_hand, finger_only; columns: predicted


@pytest.fixture(scope="module")
def hot3d() -> rwsdk.HOIDemo:
    if not (HOT3D / "P0003_c701bd11").is_dir():
        pytest.skip(f"HOT3D excerpt not found at {HOT3D}")
    if "hot3d" not in {r.name for r in rwsdk.list_plugins("reader")}:
        pytest.skip("the hot3d reader (rwsdk-readers) is not installed")
    demo = rwsdk.load_demo(HOT3D / "P0003_c701bd11", reader="hot3d", object_library=HOT3D / "object_library")
    return rwsdk.canonicalize(demo)[0]


def test_hot3d_has_no_hold(hot3d):
    for o in hot3d.objects:
        p = o.positions[o.valid]
        assert np.linalg.norm(p - p[0], axis=1).max() < 0.014  # 1.33 cm at most: nothing is carried here
    for side in ("left", "right"):
        for o in hot3d.objects:
            st = GraspStateObject().estimate(hot3d, side=side, object=o.name)
            assert holds(st.segments) == [], (side, o.name)


def test_panda_report_grasp_segments(canon, tmp_path):
    """``rwsdk retarget --json`` reports the holds of the trajectory; a retimed one maps them back to the take's clock."""
    import subprocess
    import sys

    pytest.importorskip("rwsdk_arms", reason="the first-party arms distribution is not installed")
    from rwsdk.retargeting import report_for

    g0, g1 = truth()["grasp"]
    cmd = [sys.executable, "-m", "rwsdk", "retarget", str(TAKE), "-e", "panda", "--hand", "right", "--json"]
    doc = json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)
    ((start, end),) = doc["grasp_segments"]
    assert abs(start - g0) <= 3 and abs(end - g1) <= 3, (doc["grasp_segments"], (g0, g1))
    emb = rwsdk.get_embodiment("panda")
    traj = rwsdk.retarget(canon, emb, hand="right", retime=True)
    report = report_for(emb, traj)
    ((rs, re),) = report["grasp_segments"]
    assert traj.gripper[rs:re].min() == 1.0 and traj.gripper[rs - 1] < 1.0 and traj.gripper[re] < 1.0
    ((t0, t1),) = report["grasp_segments_source_s"]
    f0, f1 = (np.array([t0, t1]) - canon.timestamps[0]) * canon.fps
    assert abs(f0 - g0) <= 3 and abs(f1 + 1 - g1) <= 3, ((f0, f1), (g0, g1))
