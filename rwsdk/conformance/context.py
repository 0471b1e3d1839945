"""What a check sees: the plugin, its declaration, run options, a scratch directory and a per-run cache."""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rwsdk.conformance.declaration import Declaration

DEFAULT_BUDGET = {
    "fk_ms": 5.0,
    "retarget_ms_per_frame": 100.0,
    "read_s": 30.0,
    "estimate_s": 30.0,
    "replay_s": 60.0,
}
"""Performance budgets [ms or s] used when ``enforce_budget`` is asked and the plugin declares none."""


class ModelLoadFailed(Exception):
    """The embodiment's model failed to load in an earlier check of this run (that check shows the traceback)."""

    def __init__(self, reason: str):
        super().__init__(f"the model does not load (first reported by an earlier check): {reason[:200]}")


@dataclass
class Context:
    """Inputs of every check.

    Attributes:
        name, kind: the plugin; plugin: the loaded object; factory: makes a fresh instance (or None).
        declaration: what the plugin declares; seed: base seed of every random sample.
        samples_n: number of random configurations / poses per sampling check.
        enforce_budget: fail ``common.performance`` when a measured number exceeds its budget.
        registry: the registry the plugin came from (estimators / embodiments used by other checks).
    """

    name: str
    kind: str
    plugin: Any
    declaration: Declaration
    factory: Any = None
    registry: Any = None
    seed: int = 0
    samples_n: int = 40
    enforce_budget: bool = False
    cache: dict[str, Any] = field(default_factory=dict)
    _tmp: Any = None

    def rng(self, salt: int = 0) -> np.random.Generator:
        """A seeded generator; the same check with the same seed samples the same values."""
        return np.random.default_rng([self.seed, salt])

    @property
    def tmpdir(self) -> Path:
        """Scratch directory removed when the run ends."""
        if self._tmp is None:
            self._tmp = tempfile.TemporaryDirectory(prefix=f"rwsdk-conformance-{self.name}-")
        return Path(self._tmp.name)

    def budget(self, key: str) -> float:
        return self.declaration.budget.get(key, DEFAULT_BUDGET.get(key, float("inf")))

    def model(self) -> Any:
        """The embodiment's kinematic model (``plugin.model``), loaded once; a load failure is raised again, short."""
        if "model_error" in self.cache:
            raise ModelLoadFailed(self.cache["model_error"])
        if "model" not in self.cache:
            try:
                self.cache["model"] = self.plugin.model
            except Exception as exc:
                self.cache["model_error"] = f"{type(exc).__name__}: {exc}"
                raise
        return self.cache["model"]

    def frames(self) -> Any:
        """The embodiment's :class:`~rwsdk.conformance.frames.FrameKinematics` adapter, built once (same failure rule)."""
        from rwsdk.conformance.frames import frame_kinematics

        if "frames_error" in self.cache:
            raise ModelLoadFailed(self.cache["frames_error"])
        if "frames" not in self.cache:
            try:
                self.cache["frames"] = frame_kinematics(self.plugin)
            except Exception as exc:
                self.cache["frames_error"] = f"{type(exc).__name__}: {exc}"
                raise
        return self.cache["frames"]

    def close(self) -> None:
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None
