"""k-nearest-neighbour gesture classifier: whole-hand vs finger-only, on hand-shape features.

Prototypes are feature vectors (:mod:`rwsdk_grasp.features`) with class codes into
:data:`rwsdk.GESTURES` (0 ``whole_hand``, 1 ``finger_only``). Features are standardised with the
prototypes' mean and standard deviation; a query takes the majority class of its ``k`` nearest
prototypes (Euclidean, ties broken towards the nearest neighbour's class).

The shipped prototype set ``rwsdk_grasp/data/gesture_prototypes.npz`` is made by
:mod:`rwsdk_grasp.prototypes` from real hand shapes. Refit with your own labelled shapes::

    clf = GestureClassifier.fit(hand_features(keypoints), labels, k=5)
    clf.save("my_prototypes.npz")
    estimator.estimate(demo, prototypes="my_prototypes.npz")
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rwsdk.core import GESTURES
from rwsdk.errors import FileFormatError, ShapeError, ValidationError
from rwsdk_grasp.features import FEATURE_NAMES

DEFAULT_PROTOTYPES = "data/gesture_prototypes.npz"


def _codes(labels: ArrayLike) -> NDArray[np.int64]:
    """Class codes from codes or names (``"whole_hand"`` / ``"finger_only"``)."""
    lab = np.asarray(labels)
    if lab.dtype.kind in "US":
        bad = sorted(set(lab.tolist()) - set(GESTURES))
        if bad:
            raise ValidationError("GestureClassifier.labels", f"names among {list(GESTURES)}", f"{bad}")
        return np.array([GESTURES.index(x) for x in lab.tolist()], dtype=np.int64)
    if lab.dtype.kind not in "iu" or ((lab < 0) | (lab >= len(GESTURES))).any():
        raise ValidationError("GestureClassifier.labels", f"integer codes in [0, {len(GESTURES) - 1}]", f"{np.unique(lab)!r}")
    return lab.astype(np.int64)


class GestureClassifier:
    """kNN over standardised hand-shape features.

    Args:
        features: (N, F) prototype features, finite.
        labels: (N,) codes into :data:`rwsdk.GESTURES` or their names.
        k: neighbours that vote (odd keeps two-class votes untied), 1 <= k <= N.
        meta: free-form provenance saved with the prototypes (rule, source, frames).
    """

    def __init__(self, features: ArrayLike, labels: ArrayLike, k: int = 5, meta: dict[str, Any] | None = None):
        X = np.asarray(features, dtype=float)
        if X.ndim != 2 or X.shape[1] != len(FEATURE_NAMES):
            raise ShapeError("GestureClassifier.features", f"shape (N, {len(FEATURE_NAMES)})", f"shape {X.shape}")
        if not np.isfinite(X).all():
            raise ValidationError("GestureClassifier.features", "finite prototype features", "NaN or inf")
        y = _codes(labels)
        if y.shape != (len(X),):
            raise ShapeError("GestureClassifier.labels", f"shape ({len(X)},)", f"shape {y.shape}")
        if not (1 <= int(k) <= len(X)):
            raise ValidationError("GestureClassifier.k", f"an integer in [1, {len(X)}]", repr(k))
        self.features, self.labels, self.k = X, y, int(k)
        self.mean = X.mean(axis=0)
        std = X.std(axis=0)
        self.std = np.where(std > 1e-12, std, 1.0)
        self.meta = dict(meta or {})

    @classmethod
    def fit(cls, features: ArrayLike, labels: ArrayLike, k: int = 5, meta: dict[str, Any] | None = None) -> GestureClassifier:
        """A classifier whose prototypes are exactly these labelled features."""
        return cls(features, labels, k, meta)

    @classmethod
    def from_prototypes(cls, path: str | Path | None = None) -> GestureClassifier:
        """Load a prototype file written by :meth:`save`; None: the shipped default set."""
        if path is None:
            with resources.as_file(resources.files("rwsdk_grasp") / DEFAULT_PROTOTYPES) as p:
                return cls.from_prototypes(p)
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                data = {key: z[key] for key in z.files}
        except (OSError, ValueError) as exc:
            raise FileFormatError(path, f"not a readable npz prototype file ({exc})") from None
        for key in ("features", "labels", "k", "feature_names"):
            if key not in data:
                raise FileFormatError(path, f"missing array {key!r} (has {sorted(data)})")
        names = tuple(data["feature_names"].tolist())
        if names != FEATURE_NAMES:
            raise FileFormatError(path, f"feature_names {names} differ from this version's {FEATURE_NAMES}")
        meta = {key: data[key].tolist() for key in data if key not in ("features", "labels", "k", "feature_names")}
        try:
            return cls(data["features"], data["labels"], int(data["k"]), meta)
        except ValidationError as exc:
            raise FileFormatError(path, str(exc)) from None

    def save(self, path: str | Path) -> Path:
        """Write the prototypes, k and meta to an npz file (no pickles)."""
        path = Path(path)
        extra = {key: np.asarray(v) for key, v in self.meta.items()}
        np.savez(
            path, features=self.features, labels=self.labels, k=np.int64(self.k), feature_names=np.array(FEATURE_NAMES), **extra
        )
        return path

    def vote(self, features: ArrayLike) -> NDArray[np.float64]:
        """Fraction of the k nearest prototypes that are ``finger_only``: (..., F) -> (...); NaN rows -> NaN."""
        Q = np.asarray(features, dtype=float)
        if Q.shape[-1:] != (len(FEATURE_NAMES),):
            raise ShapeError("GestureClassifier.features", f"shape (..., {len(FEATURE_NAMES)})", f"shape {Q.shape}")
        flat = Q.reshape(-1, Q.shape[-1])
        ok = np.isfinite(flat).all(axis=1)
        out = np.full(len(flat), np.nan)
        if ok.any():
            A = (flat[ok] - self.mean) / self.std
            P = (self.features - self.mean) / self.std
            d2 = (A**2).sum(1)[:, None] - 2.0 * A @ P.T + (P**2).sum(1)[None, :]
            nn = np.argsort(d2, axis=1, kind="stable")[:, : self.k]
            votes = (self.labels[nn] == GESTURES.index("finger_only")).mean(axis=1)
            tie = votes == 0.5
            votes[tie] = self.labels[nn[tie, 0]].astype(float)
            out[ok] = votes
        return out.reshape(Q.shape[:-1])

    def predict(self, features: ArrayLike) -> NDArray[np.int64]:
        """Class codes (..., F) -> (...); rows with NaN features get -1 (no class)."""
        v = self.vote(features)
        return np.where(np.isnan(v), -1, (v > 0.5).astype(np.int64))
