"""Contact labels on the bundled TACO take and the gesture classifier's confusion matrix against them.

The labels come from which hand segments touch the roller's mesh (``rwsdk_grasp.contact_labels``), not from the
hand-shape rule that labelled the classifier's prototypes. No accuracy bound is asserted: the tests check the
labels against the grasp-truth tool's independent contact counts and against the rule written out here, that
the matrix accounts for every scored frame, and that docs/estimators/grasp.md reports what is measured.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import rwsdk
from rwsdk.errors import FileFormatError, ValidationError

ROOT = Path(__file__).resolve().parents[3]
TACO = ROOT / "plugins" / "rwsdk-readers" / "tests" / "data" / "hoi_taco"
TAKE = TACO / "taco_20231104_010.npz"
DOC = ROOT / "docs" / "estimators" / "grasp.md"

pytestmark = [
    pytest.mark.filterwarnings("ignore::UserWarning"),  # the reader's mirrored-mesh note
    pytest.mark.skipif(not TAKE.is_file(), reason=f"TACO take not found at {TAKE}"),
]


@pytest.fixture(scope="module")
def cl():
    pytest.importorskip("trimesh")
    if "hoi_npz" not in {r.name for r in rwsdk.list_plugins("reader")}:
        pytest.skip("the hoi_npz reader (rwsdk-readers) is not installed")
    from rwsdk_grasp.contact_labels import contact_labels

    return contact_labels(TAKE)


@pytest.fixture(scope="module")
def report(cl):
    from rwsdk_grasp.contact_labels import evaluate

    return evaluate(TAKE)


def rule(touching: set[str]) -> str:
    """The module's rule written out on one frame's set of touching segments (contact frames only)."""
    distal = {d for d in ("thumb", "index", "middle", "ring", "pinky") if f"{d}_distal" in touching}
    if "palm" in touching or len(distal) >= 4:
        return "whole_hand"
    ring_pinky = any(s.startswith(("ring", "pinky")) for s in touching)
    if not ring_pinky and "thumb" in distal and distal & {"index", "middle"}:
        return "finger_only"
    return "other"


def test_labels_follow_the_contact_and_the_rule(cl):
    from rwsdk_grasp.contact_labels import LABELS, SEGMENTS

    truth = json.loads((TACO / "grasp_truth.json").read_text())
    T = truth["frames"]
    counts = cl.counts()
    assert sum(counts.values()) == T == len(cl.labels) and counts["invalid"] == 0
    # the grasp-truth tool counts the vertices within 5 mm its own way (raw arrays, no reader rotation)
    assert cl.contact_vertices.tolist() == truth["contact_vertices"]
    contact = np.array(truth["contact_vertices"]) >= 20
    assert ((cl.labels != LABELS["none"]) == contact).all()
    names = {v: k for k, v in LABELS.items()}
    for t in np.flatnonzero(contact):
        touching = {s for s, on in zip(SEGMENTS, cl.touching[t]) if on}
        assert names[int(cl.labels[t])] == rule(touching), (t, touching)
    # the hand is 3 cm away at frame 0 and leaves the roller after the set-down: nothing labelled there
    c0, c1 = truth["contact"]
    assert (cl.labels[:c0] == LABELS["none"]).all() and (cl.labels[c1:] == LABELS["none"]).all()
    # the carry, [grasp start, grasp end), is in contact throughout, and the palm touches on most of it
    g0, g1 = truth["grasp"]
    assert (cl.labels[g0:g1] >= LABELS["other"]).all()
    assert cl.touching[g0:g1, SEGMENTS.index("palm")].mean() > 0.5


def test_confusion_matrix_accounts_for_every_scored_frame(cl, report):
    from rwsdk_grasp import GestureClassifier, hand_features
    from rwsdk_grasp.contact_labels import confusion

    C = np.array(report["confusion"])
    counts = report["counts"]
    assert report["unclassified"] == 0  # every TACO frame has finite features
    assert C.sum() == report["scored"] == counts["whole_hand"] + counts["finger_only"]
    assert C.sum(axis=1).tolist() == [counts["whole_hand"], counts["finger_only"]]
    assert report["labels"] == cl.labels.tolist()
    kp = rwsdk.load_demo(TAKE).hand("right").keypoints
    predicted = GestureClassifier.from_prototypes().predict(hand_features(kp))
    assert report["predicted"] == predicted.tolist()
    labels = np.array(report["labels"])
    for i in range(2):
        for j in range(2):
            assert C[i, j] == int(((labels == i) & (predicted == j)).sum())
    assert confusion(labels, predicted).tolist() == report["confusion"]
    with pytest.raises(ValidationError):
        confusion(labels, predicted[:-1])


def test_docs_report_the_measured_matrix(report):
    """docs/estimators/grasp.md carries the table the module prints, row for row."""
    from rwsdk_grasp.contact_labels import markdown

    if not DOC.is_file():
        pytest.skip(f"{DOC} not found")
    text = DOC.read_text()
    for line in markdown(report).splitlines():
        if line.startswith("| whole_hand") or line.startswith("| finger_only"):
            assert line in text, line
    c = report["counts"]
    assert f"other {c['other']}, none {c['none']}" in text


def take_copy(tmp_path: Path, frames: int = 12, drop: tuple[str, ...] = (), **extra) -> Path:
    """A short copy of the TACO take (its first ``frames`` frames), without the keys in ``drop``, plus ``extra``."""
    with np.load(TAKE, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    T = len(data["right_mano_verts"])
    for k, v in list(data.items()):
        if k == "object_poses":
            data[k] = v[:, :frames]
        elif getattr(v, "ndim", 0) >= 1 and len(v) == T and k.startswith("right_") and k != "right_mano_faces":
            data[k] = v[:frames]
    for k in drop:
        data.pop(k)
    data.update(extra)
    shutil.copy(TACO / "roller.obj", tmp_path / "roller.obj")
    out = tmp_path / "take.npz"
    np.savez(out, **data)
    return out


def test_invalid_frames_are_marked_not_labelled(tmp_path, cl):
    from rwsdk_grasp.contact_labels import LABELS, contact_labels

    valid = np.ones(30, bool)
    valid[[3, 20]] = False
    short = contact_labels(take_copy(tmp_path, frames=30, right_valid=valid))
    assert short.labels[[3, 20]].tolist() == [LABELS["invalid"]] * 2
    keep = np.flatnonzero(valid)
    assert short.labels[keep].tolist() == cl.labels[:30][keep].tolist()


def test_bad_inputs_are_typed_errors(tmp_path, cl):
    from rwsdk_grasp.contact_labels import contact_labels

    take = take_copy(tmp_path)
    with pytest.raises(ValidationError, match="side"):
        contact_labels(take, side="left")
    with pytest.raises(ValidationError, match="object"):
        contact_labels(take, object="mug")
    with pytest.raises(ValidationError, match="mesh"):
        contact_labels(take_copy(tmp_path, drop=("object_meshes",)))
    with pytest.raises(ValidationError, match="object"):
        contact_labels(take_copy(tmp_path, drop=("object_meshes", "object_names", "object_poses")))
    # the joints form has no hand surface: MANO-order joints from the reader's own keypoints
    kp = rwsdk.load_demo(take).hand("right").keypoints
    mano_from_mp = [0, 13, 14, 15, 16, 1, 2, 3, 17, 4, 5, 6, 18, 10, 11, 12, 19, 7, 8, 9, 20]
    joints = np.empty_like(kp)
    joints[:, mano_from_mp] = kp
    drop = ("right_mano_verts", "right_mano_faces", "right_mano_pose", "right_mano_trans", "right_mano_betas")
    with pytest.raises(FileFormatError, match="mano_verts"):
        contact_labels(take_copy(tmp_path, drop=drop, right_joints=joints))


def test_rule_on_every_combination_of_touching_segments():
    """All 2**11 sets of touching segments, on contact and non-contact frames, against the rule written out above
    (TACO exercises only whole_hand and other; this reaches finger_only too)."""
    from rwsdk_grasp.contact_labels import LABELS, SEGMENTS, label_touching

    n = len(SEGMENTS)
    touching = ((np.arange(2**n)[:, None] >> np.arange(n)[None, :]) & 1).astype(bool)
    names = {v: k for k, v in LABELS.items()}
    got = label_touching(touching, np.ones(len(touching), bool))
    want = [rule({s for s, on in zip(SEGMENTS, row) if on}) for row in touching]
    assert [names[int(c)] for c in got] == want
    assert {w: want.count(w) for w in set(want)}["finger_only"] == 3 * 2**3  # tips: thumb + (index|middle|both); free: 3 proximal
    assert (label_touching(touching, np.zeros(len(touching), bool)) == LABELS["none"]).all()
