"""``gripper_pose``: hand keypoints -> per-frame gripper pose, switching construction by gesture.

Per frame both constructions of :mod:`rwsdk_grasp.frames` are computed; the kNN classifier picks
one per frame, :func:`rwsdk_grasp.temporal.hysteresis_labels` debounces the choice (a switch needs
``k_hysteresis`` consecutive frames), and at every switch the pose is blended from the old to the
new construction over ``blend_frames`` frames centred on the switch (geodesic on rotations, linear
on positions), so the gripper moves at most (gap between constructions) / blend_frames per frame
from the switch itself.

Sign of the whole-hand z: by handedness (right: +1, left: -1); when an object track is near the
hand, the object decides for the whole sequence: if on the frames within ``near_radius`` the palm
normal points away from the object on average, z (and y) are flipped and a warning says the hand
side may be mislabelled.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rwsdk.core import GESTURES, HOIDemo
from rwsdk.errors import ValidationError
from rwsdk_grasp._inputs import check_options, hand_of, nearest_object, usable
from rwsdk_grasp.classifier import GestureClassifier
from rwsdk_grasp.features import hand_features, palm_centre
from rwsdk_grasp.frames import blend_poses, construction_poses, smooth_poses
from rwsdk_grasp.temporal import hysteresis_labels

OPTIONS = (
    "side",
    "d_z",
    "k_hysteresis",
    "blend_frames",
    "smooth_frames",
    "classifier",
    "prototypes",
    "gesture",
    "near_radius",
    "object",
)


@dataclass(frozen=True, eq=False)
class GripperPoses:
    """Output of ``gripper_pose`` for one hand over T frames.

    Attributes:
        poses: (T, 4, 4) gripper poses in the demo's frame (z approach, y closing); NaN where invalid.
        gesture: (T,) codes into :data:`rwsdk.GESTURES` after hysteresis.
        raw_gesture: (T,) per-frame classifier codes (-1 where the shape could not be classified).
        blend: (T,) weight of the finger-only construction actually used (0..1).
        whole_hand, finger_only: (T, 4, 4) the two constructions, for inspection.
        valid: (T,) frames with a pose.
        z_sign: +1, or -1 when the object flipped the whole-hand palm normal.
    """

    poses: NDArray[np.float64]
    gesture: NDArray[np.int64]
    raw_gesture: NDArray[np.int64]
    blend: NDArray[np.float64]
    whole_hand: NDArray[np.float64]
    finger_only: NDArray[np.float64]
    valid: NDArray[np.bool_]
    z_sign: float


def _blend_weights(gesture: NDArray[np.int64], blend_frames: int) -> NDArray[np.float64]:
    """Finger-only weight (T,): the class indicator with linear ramps of ``blend_frames`` frames
    centred on each switch (a switch at frame s ramps over [s - B/2, s + B/2))."""
    g = (gesture == GESTURES.index("finger_only")).astype(float)
    if blend_frames <= 1:
        return g
    w = g.copy()
    half = blend_frames // 2
    for s in np.flatnonzero(np.diff(gesture)) + 1:
        a, b = g[s - 1], g[s]
        for i in range(blend_frames):
            f = s - half + i
            if 0 <= f < len(w):
                w[f] = a + (b - a) * (i + 1) / (blend_frames + 1)
    return w


class GripperPoseEstimator:
    """Entry point ``gripper_pose``: ``estimate(demo, side="right", **options) -> GripperPoses``.

    Options: ``d_z`` [m] whole-hand offset along z (default 0.04, from the palm centre into the
    grasp; 0 is the paper's raw palm centre), ``k_hysteresis`` frames (5), ``blend_frames`` (8),
    ``smooth_frames`` (1: off; a centred moving average of the poses over that many frames, for
    noisy keypoints),
    ``classifier`` (a :class:`GestureClassifier`) or ``prototypes`` (path to an npz), ``gesture``
    (``"auto"``, ``"whole_hand"`` or ``"finger_only"`` to force one construction),
    ``near_radius`` [m] (0.15) and ``object`` (name) for the z sign check.
    """

    name = "gripper_pose"
    capabilities = frozenset({"demo_input"})  # estimate(demo): rwsdk.plugins.protocols.Estimator

    def estimate(self, demo: HOIDemo, side: str = "right", **options: Any) -> GripperPoses:
        check_options(self.name, options, OPTIONS)
        hand = hand_of(demo, side, self.name)
        d_z = float(options.get("d_z", 0.04))
        k = int(options.get("k_hysteresis", 5))
        blend_frames = int(options.get("blend_frames", 8))
        smooth = int(options.get("smooth_frames", 1))
        mode = options.get("gesture", "auto")
        if mode not in ("auto", *GESTURES):
            raise ValidationError("gripper_pose.gesture", "'auto', 'whole_hand' or 'finger_only'", repr(mode))
        if k < 1 or blend_frames < 0 or not np.isfinite(d_z):
            raise ValidationError(
                "gripper_pose options", "k_hysteresis >= 1, blend_frames >= 0, finite d_z", f"{k}, {blend_frames}, {d_z}"
            )
        kp = np.where(usable(hand)[:, None, None], hand.keypoints, np.nan)
        W, F = construction_poses(kp, side, d_z)
        z_sign = self._z_sign(demo, side, kp, W, options)
        if z_sign < 0:
            W, F = construction_poses(kp, side, d_z, z_sign=-1.0)
        feats = hand_features(kp)
        if mode == "auto":
            clf = options.get("classifier") or GestureClassifier.from_prototypes(options.get("prototypes"))
            raw = clf.predict(feats)
        else:
            raw = np.where(np.isfinite(feats).all(axis=1), GESTURES.index(mode), -1)
        ok = raw >= 0
        gesture = hysteresis_labels(raw, ok, k)
        w = _blend_weights(gesture, blend_frames)
        poses = blend_poses(W, F, w)
        valid = np.isfinite(poses).all(axis=(1, 2)) & usable(hand)
        poses = smooth_poses(np.where(valid[:, None, None], poses, np.nan), valid, smooth)
        return GripperPoses(poses, gesture, raw, w, W, F, valid, z_sign)

    @staticmethod
    def _z_sign(demo: HOIDemo, side: str, kp: NDArray[np.float64], W: NDArray[np.float64], options: dict[str, Any]) -> float:
        """+1 or -1 from the object (see module doc); +1 when no object is near."""
        centre = palm_centre(kp)
        ok = np.isfinite(W).all(axis=(1, 2))
        radius = float(options.get("near_radius", 0.15))
        obj = demo.object(options["object"]) if options.get("object") else nearest_object(demo, centre, ok, radius)
        if obj is None:
            return 1.0
        m = ok & obj.valid & (np.linalg.norm(obj.positions - centre, axis=1) < radius)
        if not m.any():
            return 1.0
        to_obj = obj.positions[m] - centre[m]
        score = float(np.mean(np.einsum("ti,ti->t", W[m, :3, 2], to_obj)))
        if score < 0:
            warnings.warn(
                f"gripper_pose: the palm normal of the {side} hand points away from object {obj.name!r} on average; "
                "flipping z for the whole sequence (is the hand side mislabelled?)",
                UserWarning,
                stacklevel=3,
            )
            return -1.0
        return 1.0
