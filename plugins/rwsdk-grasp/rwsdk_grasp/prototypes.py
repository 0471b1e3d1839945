"""The shipped gesture prototypes: real hand shapes labelled by a stated rule.

Source: the 621-frame real right-hand recording bundled with rwsdk
(``rwsdk/samples/mediapipe_right_hand/right_hand_keypoints.npy``, dex-retargeting, MIT). The
prototypes are its even frames (0, 2, ..., 620: 311 shapes); the odd frames are held out for
testing.

Labelling rule (:func:`label_rule`), on the features of :mod:`rwsdk_grasp.features`:
a shape is ``finger_only`` when the thumb and index tips are close (``pinch < 0.45`` palm sizes)
while the middle, ring and little fingers are not wrapped (their mean curl < 2.0 rad); everything
else (open hands, power grasps, fists, a thumb pressed on curled fingers) is ``whole_hand``.

Regenerate the file (deterministic: the tests rebuild it and compare the arrays)::

    python -m rwsdk_grasp.prototypes plugins/rwsdk-grasp/rwsdk_grasp/data/gesture_prototypes.npz
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Final

import numpy as np
from numpy.typing import NDArray

from rwsdk_grasp.classifier import GestureClassifier
from rwsdk_grasp.features import FEATURE_NAMES, hand_features

PINCH_MAX: Final = 0.45
OTHER_CURL_MAX: Final = 2.0  # [rad]
DEFAULT_K: Final = 5
RULE: Final = (
    f"finger_only iff pinch < {PINCH_MAX} and mean(curl_middle, curl_ring, curl_pinky) < {OTHER_CURL_MAX} rad, else whole_hand"
)
SOURCE: Final = "rwsdk/samples/mediapipe_right_hand/right_hand_keypoints.npy (dex-retargeting, MIT), even frames"


def label_rule(features: NDArray[np.float64]) -> NDArray[np.int64]:
    """The documented labelling rule: features (..., 11) -> codes (...) (1 finger_only, 0 whole_hand)."""
    f = np.asarray(features, dtype=float)
    pinch = f[..., FEATURE_NAMES.index("pinch")]
    others = f[..., [FEATURE_NAMES.index(n) for n in ("curl_middle", "curl_ring", "curl_pinky")]].mean(axis=-1)
    return ((pinch < PINCH_MAX) & (others < OTHER_CURL_MAX)).astype(np.int64)


def build_prototypes(keypoints: NDArray[np.float64], k: int = DEFAULT_K) -> GestureClassifier:
    """Prototypes from the even frames of real keypoints (N, 21, 3) [m], labelled by :func:`label_rule`."""
    frames = np.arange(0, len(keypoints), 2)
    feats = hand_features(keypoints[frames])
    meta = {"frames": frames, "rule": np.array(RULE), "source": np.array(SOURCE)}
    return GestureClassifier.fit(feats, label_rule(feats), k=k, meta=meta)


def main(argv: list[str] | None = None) -> int:
    """``python -m rwsdk_grasp.prototypes OUT.npz``: rebuild the shipped prototypes from the sample."""
    from rwsdk.synthetic import real_hand_shapes

    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        sys.stderr.write("usage: python -m rwsdk_grasp.prototypes OUT.npz\n")
        return 2
    clf = build_prototypes(real_hand_shapes())
    clf.save(Path(args[0]))
    sys.stdout.write(f"{args[0]}: {len(clf.labels)} prototypes, {int(clf.labels.sum())} finger_only\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
