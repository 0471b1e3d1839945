"""The gesture classifier against hand-object contact labels on every real take with an object
(docs/estimators/grasp.md, "Measured" and "On a real grasp").

    .venv/bin/python benchmarks/gesture_contact_eval.py                 # bundled takes (+ ../shared/data when present)
    .venv/bin/python benchmarks/gesture_contact_eval.py --json-out g.json

- **TACO** (posed MANO mesh + roller mesh): every frame labelled by :mod:`rwsdk_grasp.contact_labels` (which hand
  segments touch the roller's surface), then the shipped classifier's raw per-frame class on the same frames:
  confusion matrix, label counts, the classifier's finger-only vote on the scored frames. For comparison, the
  matrix against the whole-finger labels of ``plugins/rwsdk-grasp/tools/grasp_truth.py`` (``grasp_truth.json``).
- **HOT3D** (UmeTrack skeleton, no hand mesh): the mesh rule cannot run; what decides whether any frame could be a
  contact frame is how close the hand comes to each object: the nearest keypoint to the object's mesh surface
  (objects with a mesh) or to its origin (without one), over all frames, per hand.
- **OMOMO** (``../shared/data/body_omomo``, only there): a body take (SMPL-H joints): no 21-keypoint hand, no
  fingertips and rigid fingers, so neither the labels nor the classifier apply; listed with the reason.

Nothing here is thresholded; the exit status is 0 unless a take fails to load.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared" / "data"
TACO = REPO / "plugins/rwsdk-readers/tests/data/hoi_taco/taco_20231104_010.npz"
HOT3D = [
    (REPO / "tests/data/hot3d/P0003_c701bd11", REPO / "tests/data/hot3d/object_library"),
    (SHARED / "hoi_hot3d_aria/P0003_c701bd11", SHARED / "hoi_hot3d_aria/object_library"),
]
OMOMO = SHARED / "body_omomo/omomo_sub10_largebox_049.npz"


def taco() -> dict[str, Any]:
    """The contact-label evaluation of the TACO take, and the same classifier against grasp_truth.json's labels."""
    from rwsdk_grasp.contact_labels import confusion, evaluate

    report = evaluate(TACO)
    truth = json.loads((TACO.parent / "grasp_truth.json").read_text())
    old = confusion(np.array(truth["gesture_labels"]), np.array(report["predicted"]))
    votes = np.array([np.nan if v is None else v for v in report["finger_only_vote"]])
    scored = np.array(report["labels"]) >= 0
    return {
        **{k: report[k] for k in ("take", "side", "object", "frames", "rule", "counts", "confusion", "scored")},
        "finger_only_vote_on_scored": [float(np.nanmin(votes[scored])), float(np.nanmax(votes[scored]))],
        "predicted_counts_all_frames": np.bincount(np.array(report["predicted"]) + 1, minlength=3).tolist()[1:],
        "whole_finger_rule_confusion": old.tolist(),
    }


def hot3d(folder: Path, library: Path) -> dict[str, Any]:
    """Per hand x object: nearest keypoint to the mesh surface (or the object origin) over the take [mm]."""
    from rwsdk_grasp import GestureClassifier, hand_features
    from rwsdk_grasp.contact import keypoint_surface_distance

    import rwsdk

    demo = rwsdk.load_demo(folder, reader="hot3d", object_library=library)
    clf = GestureClassifier.from_prototypes()
    out: dict[str, Any] = {"take": str(folder.relative_to(REPO.parent)), "frames": len(demo.timestamps), "hands": {}}
    for hand in demo.hands:
        frames = np.flatnonzero(hand.valid)
        pred = clf.predict(hand_features(hand.keypoints[frames]))
        near = {}
        for o in demo.objects:
            if o.mesh is not None:
                d = keypoint_surface_distance(o, hand.keypoints, frames)
                near[o.name] = {"to": "mesh surface", "mm": round(float(np.nanmin(d)) * 1000, 1)}
            else:
                rel = hand.keypoints[frames] - o.positions[frames][:, None, :]
                near[o.name] = {"to": "origin (no mesh)", "mm": round(float(np.nanmin(np.linalg.norm(rel, axis=-1))) * 1000, 1)}
        out["hands"][hand.side] = {
            "valid_frames": len(frames),
            "predicted_counts": np.bincount(pred[pred >= 0], minlength=2).tolist(),
            "nearest": near,
        }
    return out


def omomo() -> dict[str, Any]:
    """Why the body take cannot be scored (its reader gives a body, no hand track)."""
    import rwsdk

    demo = rwsdk.load_demo(OMOMO)
    return {
        "take": str(OMOMO.relative_to(REPO.parent)),
        "hands": [h.side for h in demo.hands],
        "reason": "SMPL-H joints: 15 finger joints per hand, no fingertips, fingers rigid in this take; no hand mesh",
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json-out", default=None)
    a = p.parse_args(argv)
    with warnings.catch_warnings():  # TACO's mirrored-MANO note is a UserWarning
        warnings.simplefilter("ignore", UserWarning)
        result: dict[str, Any] = {"taco": taco(), "hot3d": [hot3d(f, lib) for f, lib in HOT3D if f.is_dir()]}
        if OMOMO.is_file():
            result["omomo"] = omomo()
    t = result["taco"]
    print(f"TACO {t['take']}: counts {t['counts']}; confusion (rows truth whole_hand, finger_only) {t['confusion']}")
    print(f"  whole-finger rule (grasp_truth.json): {t['whole_finger_rule_confusion']}")
    print(f"  predicted on all frames (whole_hand, finger_only): {t['predicted_counts_all_frames']}")
    print(f"  finger-only vote on the scored frames: {t['finger_only_vote_on_scored']}")
    for h in result["hot3d"]:
        for side, r in h["hands"].items():
            near = ", ".join(f"{k} {v['mm']} ({v['to']})" for k, v in r["nearest"].items())
            print(f"HOT3D {h['take']} {side}: {r['valid_frames']} frames, predicted {r['predicted_counts']}")
            print(f"  nearest keypoint [mm]: {near}")
    if "omomo" in result:
        print(f"OMOMO {result['omomo']['take']}: hands {result['omomo']['hands']}; {result['omomo']['reason']}")
    if a.json_out:
        Path(a.json_out).write_text(json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
