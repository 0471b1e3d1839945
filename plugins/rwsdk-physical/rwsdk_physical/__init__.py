"""Physical plausibility estimators for rwsdk: hand-object penetration resolver and object scale from depth."""

from __future__ import annotations

__all__ = ["DepthObservation", "ObjectScaleFromDepth", "PenetrationReport", "PenetrationResolver", "ScaleEstimate"]


def __getattr__(name: str) -> object:  # lazy: importing the package stays cheap
    if name in ("PenetrationResolver", "PenetrationReport"):
        from rwsdk_physical import resolver

        return getattr(resolver, name)
    if name in ("ObjectScaleFromDepth", "DepthObservation", "ScaleEstimate"):
        from rwsdk_physical import scale

        return getattr(scale, name)
    raise AttributeError(name)
